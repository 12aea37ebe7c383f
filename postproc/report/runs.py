"""One run directory and its analysis tables, as the report reads them (lengths in d, times in s)."""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from inputs.rundir import RUN_YAML, RunDir

from .. import paper as P

TABLES = ("profile", "profile_fit", "msd", "diffusivity", "diffusivity_gk", "vacf", "angles", "phi_min",
          "shear_fits", "diffusivity_boot", "diffusivity_gk_boot", "flow_profile")


@dataclass
class RunData:
    """One run directory and its analysis tables (None where a table is absent); lengths in d, times in s.

    Parameters
    ----------
    path : Path
        The run directory.
    name : str
        Its name in the report (the path below results/, else the directory's name).
    meta : dict
        run.yaml: trajectory, topology, geometry in the trajectory's length unit, frame_dt (s), ...
    scene : dict
        scene.json ({} when absent).
    analysis : dict
        analysis/analysis.json of `couette analyze` ({} when absent).
    tables : dict
        {name in TABLES: DataFrame or None}, the analysis CSVs.
    timing : dict
        {stage: timing record} from timing.*.json.
    walk, chains, events : dict, optional
        Results of the report's own analyses (run_walk, chain_analysis, events_analysis), set by build_report.
    tag : str
        Short name in the figures' legends.
    _tracks : Tracks, optional
        Cache of tracks() (leave None).
    """

    path: Path
    name: str
    meta: dict
    scene: dict
    analysis: dict
    tables: dict
    timing: dict = field(default_factory=dict)
    walk: dict | None = None
    chains: dict | None = None
    events: dict | None = None
    tag: str = ""
    _tracks: object = None

    # tables by the names the figures use
    profile = property(lambda s: s.tables.get("profile"))
    profile_fit = property(lambda s: s.tables.get("profile_fit"))
    msd = property(lambda s: s.tables.get("msd"))
    diff = property(lambda s: s.tables.get("diffusivity"))
    gk = property(lambda s: s.tables.get("diffusivity_gk"))
    vacf = property(lambda s: s.tables.get("vacf"))
    angles = property(lambda s: s.tables.get("angles"))
    phi_min = property(lambda s: s.tables.get("phi_min"))
    shear_fits = property(lambda s: s.tables.get("shear_fits"))
    boot = property(lambda s: s.tables.get("diffusivity_boot"))  # the joint bootstrap tensors (None before they were written)
    gk_boot = property(lambda s: s.tables.get("diffusivity_gk_boot"))  # the same for the Green-Kubo D

    @property
    def flow(self) -> pd.DataFrame | None:
        """The profile that removes the mean flow (flow_profile.csv; profile.csv for an analysis made without it)."""
        f = self.tables.get("flow_profile")
        return f if f is not None else self.profile

    @property
    def V0(self) -> float:
        """The paper-clock wheel surface speed, d/s."""
        v = self.meta.get("wheel_speed_d_per_s") or self.scene.get("derived", {}).get("paper_v0_d_per_s")
        return float(v) if v else P.V0

    @property
    def f_mhz(self) -> float:
        """The paper's wheel frequency this run maps onto, in mHz (NaN when scene.json does not say)."""
        return float(self.scene.get("config", {}).get("drive", {}).get("paper_frequency_mhz", float("nan")))

    @property
    def frame_dt(self) -> float:
        """Time between trajectory frames, in s of the paper's clock."""
        return float(self.analysis.get("frame_dt") or self.meta.get("frame_dt"))

    @property
    def n_frames(self) -> int:
        """Number of trajectory frames analysed."""
        return int(self.analysis.get("n_frames") or self.scene.get("derived", {}).get("production_frames", 0) + 1)

    @property
    def n_grains(self) -> int:
        """Number of flowing grains analysed."""
        return int(self.analysis.get("n_grains") or self.meta.get("n_flow", 0))

    @property
    def flow_removal(self) -> str:
        """How `couette analyze` removed the mean flow ("current" or "initial")."""
        return str(self.analysis.get("flow_removal", "current"))

    @property
    def fit_window(self) -> tuple:
        """The MSD-slope fit window (T0, T1), in s."""
        return tuple(self.analysis.get("fit_window", (5.0, 30.0)))

    @property
    def bin_width(self) -> float:
        """Width of the analysis's radial bins, in d."""
        return float(self.analysis.get("bin_width", 1.0))

    @property
    def sense(self) -> int:
        """+1 if the wheel turns counter-clockwise, -1 if clockwise."""
        return int(self.meta.get("sense", 1))

    @property
    def ring_radius(self):
        """Radius of the outer ring, from run.yaml (the trajectory's length unit), or None."""
        return self.meta.get("ring_radius")

    @property
    def wheel_radius(self):
        """Radius R_i of the wheel, from run.yaml (the trajectory's length unit), or None."""
        return self.meta.get("wheel_radius")

    @property
    def label(self) -> str:
        """Legend label: name, wheel frequency (mHz) and frame rate (Hz)."""
        return f"{self.name}, f = {self.f_mhz:g} mHz, 1/Δt = {1 / self.frame_dt:.3g} Hz"

    def tracks(self):
        """The run's trajectory as postproc Tracks (flowing grains), read once.

        Returns
        -------
        Tracks
            r in d from the wheel surface, theta in rad, frame_dt in s.
        """
        if self._tracks is None:
            from .. import io as pio

            m = self.meta
            self._tracks = pio.read_tracks(
                _abs(self.path, m.get("trajectory", "traj.dcd")), _abs(self.path, m.get("topology", "system.data")),
                center=m["center"], wheel_radius=m["wheel_radius"], frame_dt=m["frame_dt"],
                diameter=m.get("diameter", 1.0), sense=int(m.get("sense", 1)), types=m.get("flow_types"))
        return self._tracks


def _abs(base: Path, p: str) -> str:
    return p if os.path.isabs(p) else str(base / p)


def _run_name(path: Path) -> str:
    parts = path.resolve().parts
    if "results" in parts:
        i = len(parts) - 1 - parts[::-1].index("results")
        rest = parts[i + 1:]
        if rest:
            return "/".join(rest)
    return path.resolve().name


def load_run(path, analysis_dir=None) -> RunData:
    """Read a run directory (run.yaml, scene.json, timing.*.json, analysis/*.csv); missing optional pieces are None/{}.

    Parameters
    ----------
    path : str or Path
        The run directory.
    analysis_dir : str or Path, optional
        The analysis tables' directory (default path/analysis).

    Returns
    -------
    RunData
        The run and its tables.

    Raises
    ------
    FileNotFoundError
        When the directory, its run.yaml or its analysis/diffusivity.csv is missing.
    """
    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"run: no such directory {path}")
    rd = RunDir(path)
    if not rd.has_run_info():
        raise FileNotFoundError(f"run: {path} has no {RUN_YAML} (give a run directory made by `couette render`)")
    meta = rd.run_info()
    scene = rd.scene() if rd.has_scene() else {}
    adir = Path(analysis_dir) if analysis_dir else path / "analysis"
    if not (adir / "diffusivity.csv").exists():
        raise FileNotFoundError(f"run: {adir} has no diffusivity.csv (run `couette analyze --config "
                                f"{path / 'run.yaml'} --out {adir}` first)")
    analysis = json.loads((adir / "analysis.json").read_text()) if (adir / "analysis.json").exists() else {}
    tables = {}
    for t in TABLES:
        f = adir / f"{t}.csv"
        tables[t] = pd.read_csv(f) if f.exists() else None
    run = RunData(path=path, name=_run_name(path), meta=meta, scene=scene, analysis=analysis, tables=tables,
                  timing=rd.timings())
    _fill_missing_tables(run)
    return run


def _fill_missing_tables(run: RunData):
    """Tables absent from an analysis directory (vacf, profile_fit, shear_fits): computed here with the analysis
    modules' own functions (the VACF from the trajectory)."""
    from .. import profile as pprof
    from ..shear_scaling import fit_shear_scaling

    if run.tables.get("profile_fit") is None and run.profile is not None:
        run.tables["profile_fit"] = pd.DataFrame([pprof.fit_profile(run.profile)])
    if run.tables.get("shear_fits") is None:
        fits = fit_shear_scaling(run.diff)
        fits.insert(0, "method", "msd")
        parts = [fits]
        if run.gk is not None:
            g = fit_shear_scaling(run.gk)
            g.insert(0, "method", "green_kubo")
            parts.append(g)
        run.tables["shear_fits"] = pd.concat(parts, ignore_index=True)
    if run.tables.get("vacf") is None:
        try:
            from .. import greenkubo as pgk

            tr = run.tracks()
            edges = np.r_[run.profile["r_lo"].to_numpy(), run.profile["r_hi"].to_numpy()[-1]]
            keep = int(np.ceil(185.0 / tr.frame_dt)) + 1
            vac = pgk.compute_vacf(tr, edges=edges, profile=run.flow, flow_removal=run.flow_removal, keep_lag=keep)
            run.tables["vacf"] = vac.table()
        except Exception as exc:  # noqa: BLE001
            run.tables["vacf"] = None
            run.analysis.setdefault("report_notes", []).append(f"VACF not computed: {exc}")
