"""The paper's random walk (section IV), vectorised over walkers, writing `couette analyze`'s msd table.

Each step dt = tau/substeps a walker at r (d) steps +-L_r(r) radially and +-L_t(r) tangentially with
equal probability, L = sqrt(2 D(r) dt), D from a `Fields` (for the paper's walk D = c^2 gamma_dot/(2 tau),
so with substeps = 1 the steps are exactly L_r = c1 gamma_dot^(1/2), L_theta = c2 gamma_dot^(1/2)).
A radial step that would cross the wheel (r < 0) is replaced by the step away from it (the paper's
rule). The walker is advected by the mean flow, x += (v(r_old) + v(r_new))/2 dt: the trapezoid
rule makes the walk's shear coupling exact to O(dt^2) in uniform shear (the pre-step rule would
bias <xy> and <xx> by O(dt/t)); the paper does not say which it used. If D_rt != 0 the two signs are
correlated so that <dr dx> = 2 D_rt dt.

Time origins: every walker starts at t = 0, spread uniformly over [r0_lo, r0_hi) in bins of
`bin_width`, the same number per bin; moments are from that start. Flow removal (msd table):
  "none"    raw tangential displacement X;
  "initial" X - v0 t with v0 = the mean of v(r0) over the walkers of the initial bin
            (initial_velocity="bin", default, as `couette analyze` does with the bin's mean angular
            velocity) or v0 = v(r0) of the walker's own start (initial_velocity="walker"; Eqs. 2-4
            hold exactly for this one in uniform shear);
  "current" X - sum of the advection it received, i.e. the mean flow at its current r removed each
            step (the paper's experimental procedure); in the walk this is exactly the sum of its
            random tangential steps.
MSDs are raw second moments <D^2> (not variances); mean_r, mean_t give the first moments and
*_se the Monte-Carlo standard errors sqrt(var(D^2)/n).
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd

from .fields import Fields

MSD_COLUMNS = ["r_lo", "r_hi", "n", "lag", "t", "msd_rr", "msd_tt", "msd_rt", "flow_removal",
               "msd_rr_se", "msd_tt_se", "msd_rt_se", "mean_r", "mean_t", "source"]
FLOW_REMOVALS = ("current", "initial", "none")


def default_lags(n_steps: int, n_max: int = 300) -> np.ndarray:
    """Lags to record: all if n_steps <= n_max, else about n_max log-spaced plus a linear grid.

    Parameters
    ----------
    n_steps : int
        Number of output steps of tau.
    n_max : int
        Largest number of lags to record (about).

    Returns
    -------
    numpy.ndarray
        Sorted unique lags in steps of tau, in [1, n_steps].
    """
    if n_steps <= n_max:
        return np.arange(1, n_steps + 1)
    lags = np.unique(np.concatenate([
        np.round(np.geomspace(1, n_steps, n_max // 2)).astype(int),
        np.round(np.linspace(1, n_steps, n_max // 2)).astype(int)]))
    return lags[(lags >= 1) & (lags <= n_steps)]


def _bin_edges(r0_range, bin_width):
    lo, hi = map(float, r0_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ValueError(f"r0_range must be (lo, hi) with hi > lo, got {r0_range}")
    if not (bin_width > 0):
        raise ValueError(f"bin_width must be > 0 d, got {bin_width}")
    n = int(round((hi - lo) / bin_width))
    if n < 1 or abs(n * bin_width - (hi - lo)) > 1e-9 * max(1.0, hi - lo):
        raise ValueError(f"r0_range length {hi - lo} d must be a whole number of bin_width {bin_width} d")
    return lo + bin_width * np.arange(n + 1)


class _Signs:
    """+-1 int8 signs from random bytes (numpy Generator.bytes + unpackbits), drawn in blocks of steps.

    Hand-written because drawing each step's signs with Generator.random/integers costs ~4 ns a
    walker against ~0.3 ns here, which is most of the walk's time.
    """

    def __init__(self, rng, n, block=32):
        self.rng, self.n, self.block = rng, n, block
        self.buf, self.i = None, block

    def next(self):
        if self.i >= self.block:
            b = np.unpackbits(np.frombuffer(self.rng.bytes((self.n * self.block + 7) // 8), np.uint8))
            b = b[: self.n * self.block].reshape(self.block, self.n).view(np.int8)
            b *= 2
            b -= 1
            self.buf, self.i = b, 0
        self.i += 1
        return self.buf[self.i - 1]


def random_walk(fields: Fields, *, n_walkers: int = 100_000, n_steps: int = 1000, tau: float = 1.0,
                substeps: int = 1, r0_range=(0.0, 10.0), bin_width: float = 1.0, lags=None,
                reflect: bool = True, steps_at: str = "current", initial_velocity: str = "bin",
                seed: int = 0, return_timing: bool = False):
    """Run the paper's random walk and return the msd table (module docstring); a numerical kernel.

    Parameters
    ----------
    fields : Fields
        v(r) in d/s and D(r) in d^2/s.
    n_walkers : int
        Total number of walkers, split equally over the initial bins (rounded down).
    n_steps : int
        Number of output steps of tau.
    tau : float
        Output step, in s; each is split into `substeps` walk steps of dt = tau/substeps with L = sqrt(2 D dt).
    substeps : int
        Walk steps per tau.
    r0_range : sequence of two floats
        (r0_lo, r0_hi) of the uniform starting r, in d.
    bin_width : float
        Width of the initial-r bins, in d.
    lags : array_like, optional
        Output lags in units of tau (default `default_lags`).
    reflect : bool
        Reflecting wheel at r = 0 (False: unbounded in r).
    steps_at : str
        "current" (D at the walker's current r, the paper's walk) or "initial" (D frozen at each walker's start r0:
        the paper's "gamma_dot made uniform" check).
    initial_velocity : str
        "bin" or "walker": the v0 of the "initial" flow removal (module docstring).
    seed : int
        numpy Generator seed.
    return_timing : bool
        Also return the CPU seconds spent (time.process_time).

    Returns
    -------
    pandas.DataFrame or tuple
        The msd table (MSD_COLUMNS: r_lo, r_hi in d, n, lag, t in s, msd_* and msd_*_se in d^2, mean_r, mean_t in
        d, flow_removal, source), or (table, CPU seconds) with return_timing.
    """
    if not (tau > 0):
        raise ValueError(f"tau must be > 0 s, got {tau}")
    if int(substeps) < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps}")
    if int(n_steps) < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps}")
    if initial_velocity not in ("bin", "walker"):
        raise ValueError(f"initial_velocity must be 'bin' or 'walker', got {initial_velocity!r}")
    if steps_at not in ("current", "initial"):
        raise ValueError(f"steps_at must be 'current' or 'initial', got {steps_at!r}")
    substeps, n_steps = int(substeps), int(n_steps)
    edges = _bin_edges(r0_range, bin_width)
    if reflect and edges[0] < 0:
        raise ValueError(f"r0_range must start at >= 0 d with a wall at r = 0, got {r0_range}")
    nb = edges.size - 1
    npb = int(n_walkers) // nb
    if npb < 2:
        raise ValueError(f"n_walkers must be >= 2 per bin ({nb} bins), got {n_walkers}")
    lags = default_lags(n_steps) if lags is None else np.unique(np.asarray(lags, int))
    if lags.size == 0 or lags.min() < 1 or lags.max() > n_steps:
        raise ValueError(f"lags must lie in 1..n_steps={n_steps}")
    record = np.zeros(n_steps + 1, bool)
    record[lags] = True

    cpu0 = time.process_time()
    rng = np.random.default_rng(seed)
    n = nb * npb
    r0 = (edges[:-1, None] + (edges[1] - edges[0]) * rng.random((nb, npb))).ravel()
    dt = tau / substeps
    R = r0.copy()
    X = np.zeros(n)  # raw tangential displacement
    Xc = np.zeros(n)  # random tangential steps only ("current" flow removal)
    v0, Lr, Lt = fields.step_fields(r0, dt)
    v0 = np.array(v0, float)
    v_old = v0.copy()
    v0_removed = v0 if initial_velocity == "walker" else np.repeat(v0.reshape(nb, npb).mean(1), npb)
    signs_r, signs_t = _Signs(rng, n), _Signs(rng, n)

    def correlation(r, Lr, Lt):
        """Sign correlation rho = 2 dt D_rt/(L_r L_t) so that <dr dx> = 2 D_rt dt (None if D_rt is None)."""
        if fields.D_rt is None:
            return None
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.nan_to_num(2 * dt * np.asarray(fields.D_rt(r), float) / (Lr * Lt))
        if np.any(np.abs(c) > 1 + 1e-9):
            raise ValueError("D_rt must satisfy D_rt^2 <= D_rr D_tt everywhere")
        return np.clip(c, -1, 1)

    rho = correlation(r0, Lr, Lt)
    Rn = np.empty(n)
    tmp = np.empty(n)
    rows = []
    for step in range(1, n_steps * substeps + 1):
        sr = signs_r.next()
        np.multiply(Lr, sr, out=tmp)
        np.add(R, tmp, out=Rn)
        if reflect:  # a step through the wheel becomes the step away from it
            np.add(R, Lr, out=tmp)
            np.copyto(Rn, tmp, where=Rn < 0)
        if rho is None:
            np.multiply(Lt, signs_t.next(), out=tmp)
        else:  # same sign as the drawn radial step with probability (1 + rho)/2
            st = np.where(rng.random(n) < 0.5 * (1 + rho), sr, -sr)
            np.multiply(Lt, st, out=tmp)
        Xc += tmp
        X += tmp
        if steps_at == "current":
            v_new, Lr, Lt = fields.step_fields(Rn, dt)
            rho = correlation(Rn, Lr, Lt)
        else:
            v_new = np.asarray(fields.v(Rn), float)
        np.add(v_old, v_new, out=tmp)
        tmp *= 0.5 * dt
        X += tmp
        R, Rn = Rn, R
        v_old = v_new
        if step % substeps == 0 and record[step // substeps]:
            lag = step // substeps
            rows.extend(_stats(R - r0, X, Xc, v0_removed, lag, lag * tau, edges, nb, npb))
    cpu = time.process_time() - cpu0
    df = pd.DataFrame(rows, columns=MSD_COLUMNS)
    df = df.sort_values(["flow_removal", "r_lo", "lag"], kind="stable").reset_index(drop=True)
    return (df, cpu) if return_timing else df


def _stats(dR, X, Xc, v0, lag, t, edges, nb, npb):
    """Per-bin moments and their MC standard errors at one lag (walkers are contiguous per bin)."""
    dR = dR.reshape(nb, npb)
    rr = dR * dR
    m_rr = rr.mean(1)
    se_rr = rr.std(1) / np.sqrt(npb)
    mean_r = dR.mean(1)
    out = []
    for mode, T in (("none", X), ("initial", X - v0 * t), ("current", Xc)):
        T = T.reshape(nb, npb)
        tt = T * T
        rt = dR * T
        m_tt, m_rt = tt.mean(1), rt.mean(1)
        se_tt, se_rt = tt.std(1) / np.sqrt(npb), rt.std(1) / np.sqrt(npb)
        mean_t = T.mean(1)
        for b in range(nb):
            out.append((edges[b], edges[b + 1], npb, lag, t, m_rr[b], m_tt[b], m_rt[b], mode,
                        se_rr[b], se_tt[b], se_rt[b], mean_r[b], mean_t[b], "walk"))
    return out
