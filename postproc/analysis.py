"""The analysis API in the shape MDAnalysis and freud users know: one class per measurement of Utter & Behringer.

Each class takes its input (postproc Tracks, an MDAnalysis Universe / AtomGroup with the cell's geometry, or a
postproc.streaming source of grain chunks such as a DCDSource) and an AnalysisParameters in the constructor;
``run()`` computes over the input's grain chunks (one chunk when it fits in memory), fills ``results`` and returns
the object itself; ``run_together`` runs several over one pass of the chunks::

    u = mda.Universe("system.data", "traj.dcd", atom_style="id type diameter density x y z")
    grains = u.select_atoms("type 1 2")
    params = AnalysisParameters(bin_width=1.0, fit_window=(5.0, 30.0))
    msd = PolarMSD(grains, params, center=(0, 0), wheel_radius=8.0, frame_dt=1.0).run()
    print(msd.results.diffusivity[["r_lo", "r_hi", "D_rr", "D_tt"]])

Units: r = R - R_i in mean diameters d from the wheel surface (the Universe's lengths are divided by ``diameter``),
t in seconds of the paper's clock, velocities in d/s, D in d^2/s, angles in degrees from r-hat toward theta-hat.
Every table in ``results`` is a pandas DataFrame with the columns of the matching `couette analyze` CSV.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import angles as pang
from . import diffusion as pdiff
from . import greenkubo as pgk
from . import msd as pmsd
from . import profile as pprof
from .analysis_inputs import as_source, as_tracks  # noqa: F401  (as_tracks: part of this API)
from .shear_scaling import fit_shear_scaling
from .threads import thread_limit
from .tracks import Tracks

MIN_FLOW_GRAINS = 3  # grains a thin bin of the flow-removal profile needs (VelocityProfile.results.flow_profile)
N_GROUPS = 32  # azimuthal sectors that carry the bootstraps (bootstrap.origin_sectors, at each time origin)


@dataclass(frozen=True)
class AnalysisParameters:
    """What every measurement shares.

    Parameters
    ----------
    bin_width : float
        Width of the r bins, d (paper: 1 or 0.5).
    flow_bin_width : float
        Width of the r bins of the angular-velocity profile that "current" flow removal interpolates, d. Finer than
        bin_width: linear interpolation through bin means leaves a residual flow of order omega'' w^2 / 8 whose
        slope is a spurious shear, and that shear couples to the radial steps as a positive D_rt (synthetic walkers
        with D_rt = 0 in band's flow gain ~1% of D_rr over 5-30 s at w = 1 d, none at 0.25 d,
        tests/test_flow_removal.py; on band's runs the far-field D_rt moves by -1.12e-5, -1.56e-5, -1.73e-5 d^2/s
        at 0.5, 0.25, 0.125 d against 1 d, benchmarks/results/flow_removal_resolution.md).
    fit_window : (float, float)
        MSD-slope fit window, s (paper: 5-30 s).
    gk_window : (float, float)
        Green-Kubo plateau window, s (paper: 85-185 s).
    flow_removal : str
        How the mean flow is removed from tangential displacements: "current", "initial" or "none".
    max_lag : int or None
        Longest MSD lag, frames (default: max(100 s, 2 fit_window[1]) / frame_dt).
    n_boot, seed : int
        Bootstrap resamples over azimuthal sectors (at each time origin) for the 95% CIs; the seed of the resampling.
    threads : int or None
        Threads of the kernel and the grain blocks, >= 1 (default: postproc.threads; the numbers do not change).
    """

    bin_width: float = 1.0
    flow_bin_width: float = 0.125
    fit_window: tuple = (5.0, 30.0)
    gk_window: tuple = (85.0, 185.0)
    flow_removal: str = "current"
    max_lag: int | None = None
    n_boot: int = 200
    seed: int = 0
    threads: int | None = None


class Results(dict):
    """A dict whose keys are also attributes (as MDAnalysis's Results)."""

    def __getattr__(self, key):
        try:
            return self[key]
        except KeyError as exc:
            raise AttributeError(key) from exc


class _Analysis:
    """Input and parameters in the constructor; run() fills self.results and returns self.

    The input is read as a postproc.streaming source: Tracks, an MDAnalysis Universe / AtomGroup, or a source of
    grain chunks (a DCDSource streams a DCD). Subclasses sum over grain chunks: _start() before the first chunk,
    _add(tracks, grains, cache) per chunk (grains: the chunk's slice of all grains; cache: per-chunk values shared
    by the analyses run together), _finish() after the last. seconds: wall time spent in them, s.
    """

    def __init__(self, tracks, params: AnalysisParameters | None = None, *, chunk_bytes: float | None = None,
                 **geometry):
        self.source = as_source(tracks, chunk_bytes=chunk_bytes, **geometry)
        self.params = params or AnalysisParameters()
        self.results = Results()
        self.seconds = 0.0

    def run(self):
        run_together(self)
        return self

    def _start(self):
        pass

    def _add(self, tracks: Tracks, grains: slice, cache: dict):  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def _finish(self):
        pass


def run_together(*analyses) -> None:
    """Run analyses of the same source in one pass over its grain chunks.

    Each chunk is built once and its polar coordinates shared; each analysis's `seconds` gets its own wall time, s.

    Parameters
    ----------
    *analyses : VelocityProfile, PolarMSD or GreenKubo
        Analyses of one source (ValueError otherwise); their results are filled in place.
    """
    src = analyses[0].source
    if any(a.source is not src for a in analyses):
        raise ValueError("run_together: the analyses must share one source")

    def each(step, *args):  # every analysis's step in turn, each on its own clock
        for a in analyses:
            t = time.perf_counter()
            getattr(a, step)(*args)
            a.seconds += time.perf_counter() - t

    each("_start")
    for sl in src.slices():
        with thread_limit(analyses[0].params.threads):  # a DCD chunk's conversion too (postproc.threads)
            tr = src.chunk(sl)
        each("_add", tr, sl, {})  # one cache per chunk, shared by the analyses
        del tr
    each("_finish")


def _polar(cache: dict, tracks: Tracks, profile: pd.DataFrame, mode: str, threads: int | None = None) -> dict:
    """polar_coordinates of this chunk with flow removal `mode`, computed once per chunk."""
    key = (mode, id(profile))  # analyses run together with different profiles do not share coordinates
    if key not in cache:
        cache[key] = pmsd.polar_coordinates(tracks, profile, mode, threads=threads)
    return cache[key]


def _add_sums(total, part):
    """Sums of a result over one more grain chunk (MSDResult / VACFResult: sums, group_sums, n)."""
    if total is None:
        return part
    total.sums += part.sums
    total.group_sums += part.group_sums
    total.n += part.n
    return total


class VelocityProfile(_Analysis):
    """Mean tangential velocity per r bin (paper Fig. 2) and its exponential / gaussian fits.

    Parameters
    ----------
    tracks : Tracks or MDAnalysis Universe / AtomGroup or streaming source
        The trajectory (a DCDSource streams a DCD over grain chunks).
    params : AnalysisParameters or None
        Bin width (d), windows (s), ... (default AnalysisParameters()).
    chunk_bytes : float or None
        Working memory per grain chunk, bytes (default the source's).
    **geometry : dict
        For a Universe: center, wheel_radius, diameter (its length units), frame_dt (s), sense (see
        as_tracks).

    results.edges : r bin edges, d
    results.profile : profile.csv (r_lo, r_hi, r_mid, n, v_theta and v_theta_err in d/s, Eq. 9 limits, ...)
    results.fit : dict of fit_profile (exp_a, exp_b in 1/d, gauss_*, tail_*, n_fit, n_tail)
    results.flow_profile : the same table on flow_bin_width bins, which PolarMSD and GreenKubo remove the flow with
        (flow_profile.csv; omega NaN in bins visited by fewer than MIN_FLOW_GRAINS grains, interpolated across)
    """

    def _start(self):
        src, slices = self.source, self.source.slices()
        r = src.chunk(slices[0]).r if len(slices) == 1 else np.array(src.r_range())
        self._edges = pprof.bin_edges(r, self.params.bin_width)
        w = self.params.flow_bin_width
        if not (w > 0):
            raise ValueError(f"flow_bin_width must be > 0 d, got {w}")
        self._flow_edges = None if w == self.params.bin_width else pprof.bin_edges(r, w)
        self._parts, self._flow_parts = [], []

    def _add(self, tracks, grains, cache):
        self._parts.append(pprof.profile_sums(tracks, self._edges, threads=self.params.threads))
        if self._flow_edges is not None:
            self._flow_parts.append(pprof.profile_sums(tracks, self._flow_edges, threads=self.params.threads))

    def _finish(self):
        src, edges = self.source, self._edges
        prof = pprof.profile_from_sums(pprof.combine_profile_sums(self._parts), edges, src.n_frames, src.frame_dt,
                                       src.wheel_radius)
        flow = prof if self._flow_edges is None else pprof.profile_from_sums(
            pprof.combine_profile_sums(self._flow_parts), self._flow_edges, src.n_frames, src.frame_dt, src.wheel_radius)
        if flow is not prof:  # a thin bin visited by fewer than MIN_FLOW_GRAINS grains is noise: left out (omega NaN)
            flow["omega"] = flow["omega"].where(flow["n"] >= MIN_FLOW_GRAINS)
        self._parts = self._flow_parts = []
        self.results.update(edges=edges, profile=prof, fit=pprof.fit_profile(prof), flow_profile=flow)


class _Correlations(_Analysis):
    """Shared by PolarMSD and GreenKubo: a run VelocityProfile of the source, per-chunk sums that add up over chunks."""

    def __init__(self, tracks, params: AnalysisParameters | None = None, profile: VelocityProfile | None = None, **kw):
        super().__init__(tracks, params, **kw)
        self.profile = profile if profile is not None else VelocityProfile(self.source, self.params).run()

    def _start(self):
        self._sums = None

    def _flow(self) -> pd.DataFrame:  # the profile "current" removal interpolates (VelocityProfile.results.flow_profile)
        r = self.profile.results
        return r.get("flow_profile", r.profile)

    def _kw(self) -> dict:  # the bootstrap units (each chunk's sectors per origin) are made by compute_msd / compute_vacf
        r = self.profile.results
        return dict(edges=r.edges, profile=r.profile, flow_removal=self.params.flow_removal, n_groups=N_GROUPS,
                    threads=self.params.threads)


class PolarMSD(_Correlations):
    """MSDs in the (r, theta) frame per initial-r bin (Figs. 4, 6, 7) and D from their slopes (Figs. 8, 10).

    Parameters
    ----------
    tracks, params : as for VelocityProfile
        The trajectory (Tracks, a Universe / AtomGroup, or a streaming source such as a DCDSource) and its
        AnalysisParameters or None (default AnalysisParameters()): bin width (d), MSD fit_window (s), max_lag, ...
    **kw : dict
        chunk_bytes (bytes) and, for a Universe, its geometry (see as_tracks).
    profile : VelocityProfile or None
        A VelocityProfile already run on the same source (made here when None).

    results.msd : msd.csv (r_lo, r_hi, n, t in s, msd_rr, msd_tt, msd_rt in d^2, ...)
    results.diffusivity : diffusivity.csv (D_rr, D_tt, D_rt in d^2/s with 95% CIs, shear_rate in 1/s, ...)
    results.shear_fits : D = k shear rate fits (k in d^2) for r >= 2 d
    results.samples : bootstrap tensors (n_boot x bins x 3, d^2/s), shared with DiffusionAngles
    results.msd_result : the raw postproc.msd.MSDResult, summed over grain chunks
    """

    def _start(self):
        super()._start()
        p, dt = self.params, self.source.frame_dt
        self._keep = int(np.ceil(p.fit_window[1] / dt)) + 1
        max_lag = p.max_lag if p.max_lag is not None else int(np.ceil(max(100.0, 2 * p.fit_window[1]) / dt))
        self._max_lag = max(max_lag, self._keep)

    def _add(self, tracks, grains, cache):
        pc = _polar(cache, tracks, self._flow(), self.params.flow_removal, self.params.threads)
        part = pmsd.compute_msd(tracks, max_lag=self._max_lag, keep_lag=self._keep, pc=pc, **self._kw())
        self._sums = _add_sums(self._sums, part)

    def _finish(self):
        p, res, prof = self.params, self._sums, self.profile.results.profile
        samples = pdiff.bootstrap_tensors(res, p.fit_window, p.n_boot, p.seed)
        diff = pdiff.diffusivity_table(res, p.fit_window, prof, samples=samples)
        self.results.update(msd_result=res, msd=res.table(), samples=samples, diffusivity=diff,
                            shear_fits=fit_shear_scaling(diff, samples=samples))


class GreenKubo(_Correlations):
    """Velocity autocorrelation per initial-r bin (Fig. 5) and D from its Green-Kubo plateau (Figs. 17, 18).

    Run together with a PolarMSD (run_together) it shares each chunk's polar coordinates when the flow removal
    is "current" or "none".

    Parameters
    ----------
    tracks, params, **kw, profile : as for PolarMSD
        The trajectory or streaming source; AnalysisParameters (gk_window in s, n_boot, seed, ...); chunk_bytes
        and a Universe's geometry (see as_tracks); a VelocityProfile already run on it (made here when None).

    results.vacf : vacf.csv (t in s, c_rr, c_tt, c_rt in d^2/s^2, running integrals D_*_run in d^2/s)
    results.diffusivity : diffusivity_gk.csv (D_rr, D_tt, D_rt in d^2/s with 95% CIs, gk_t0, gk_t1 in s)
    results.shear_fits : D = k shear rate fits of the Green-Kubo D (k in d^2; errors from the joint resamples)
    results.samples : joint bootstrap tensors (n_boot x bins x 3, d^2/s), diffusivity_gk_boot.csv
    results.vacf_result : the raw postproc.greenkubo.VACFResult, summed over grain chunks
    """

    def _start(self):
        super()._start()
        self._keep = int(np.ceil(self.params.gk_window[1] / self.source.frame_dt)) + 1

    def _add(self, tracks, grains, cache):
        # Green-Kubo removes the flow per step ("current") unless there is none
        mode = "none" if self.params.flow_removal == "none" else "current"
        pc = _polar(cache, tracks, self._flow(), mode, self.params.threads)
        part = pgk.compute_vacf(tracks, max_lag=self._keep, keep_lag=self._keep, pc=pc, **self._kw())
        self._sums = _add_sums(self._sums, part)

    def _finish(self):
        p, vac = self.params, self._sums
        samples = pgk.gk_bootstrap_tensors(vac, p.gk_window, p.n_boot, p.seed)
        gk = pgk.green_kubo_table(vac, p.gk_window, self.profile.results.profile, samples=samples)
        self.results.update(vacf_result=vac, vacf=vac.table(), samples=samples, diffusivity=gk,
                            shear_fits=fit_shear_scaling(gk, samples=samples))


class DiffusionAngles:
    """D_phiphi(phi) along every axis (Fig. 14) and the angle of minimum diffusivity phi_min per bin (Figs. 15, 16).

    From a PolarMSD that has run (its diffusivity and bootstrap samples).

    Parameters
    ----------
    msd : PolarMSD
        A PolarMSD that has run (ValueError otherwise).

    results.angles : angles.csv (phi_deg, D_phiphi in d^2/s with 95% CIs)
    results.phi_min : phi_min.csv (phi_min_deg by the paper's parabola and phi_min_exact_deg, with 95% CIs)
    """

    def __init__(self, msd: PolarMSD):
        if "diffusivity" not in msd.results:
            raise ValueError("DiffusionAngles needs a PolarMSD that has run (call .run() first)")
        self.msd = msd
        self.results = Results()

    def run(self):
        """Compute the tables into self.results.

        Returns
        -------
        DiffusionAngles
            self (angles in degrees, D_phiphi in d^2/s).
        """
        diff, samples = self.msd.results.diffusivity, self.msd.results.samples
        self.results.update(angles=pang.angles_table(diff, samples=samples),
                            phi_min=pang.phi_min_table(diff, samples=samples))
        return self


def shear_fits(msd: PolarMSD, gk: GreenKubo) -> pd.DataFrame:
    """shear_fits.csv: the MSD and Green-Kubo D = k shear rate fits, one `method` column (msd | green_kubo).

    Parameters
    ----------
    msd : PolarMSD
        A PolarMSD that has run.
    gk : GreenKubo
        A GreenKubo that has run.

    Returns
    -------
    pandas.DataFrame
        method, then the columns of shear_scaling.fit_shear_scaling (k in d^2, ...).
    """
    a = msd.results.shear_fits.copy()
    a.insert(0, "method", "msd")
    b = gk.results.shear_fits.copy()
    b.insert(0, "method", "green_kubo")
    return pd.concat([a, b], ignore_index=True)
