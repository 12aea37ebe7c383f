"""Deterministic moments of the shear Fokker-Planck equation with a reflecting wheel (beyond the paper).

The walker density P(r, x, t) (r >= 0 in d, x tangential in d, t in s) obeys, in the Ito form that
the random walk of `random_walk` converges to (step lengths set by D at the walker's current r),

    dP/dt = -v(r) dP/dx + d2(D_rr P)/dr2 + 2 d2(D_rt P)/dr dx + D_tt d2P/dx2,

with zero radial flux at the wheel r = 0 (and at r_max, far in the bulk). The flow direction is
homogeneous, so the x-moments m_k(r, t) = int x^k P dx obey closed 1-D equations in r:

    dm_k/dt = d2(D_rr m_k)/dr2 - 2k d(D_rt m_{k-1})/dr + k v m_{k-1} + k(k-1) D_tt m_{k-2},

with radial moment flux G_k = -d(D_rr m_k)/dr + k D_rt m_{k-1} = 0 at the walls. With
convention="fick" the diffusion term is d/dr(D_rr dm_k/dr) instead (the paper's written
div(D grad P)); the two differ by a drift dD_rr/dr.

Discretisation: cell-centred finite volumes of width h (second order in h), conservative fluxes;
time stepping BDF2 (first step backward Euler), implicit in all terms. The system is block lower
triangular (m_0 -> m_1 -> m_2), so each step is a sequence of tridiagonal solves with one LU
factorisation per step size (LAPACK gttrf/gttrs through scipy.linalg.lapack). Initial walkers are
uniform over each initial bin; the r0-weighted and v(r0)-weighted initial conditions are carried as
extra right-hand sides so that <(r - r0)^2>, "initial" flow removal X - v(r0) t and the cross
moments are exact functionals of the solution. The "current" flow removal (mean flow at the
walker's current r subtracted every instant) is the same system with v = 0.

Output: the msd table of `couette analyze` (see random_walk.MSD_COLUMNS); n = 0 and *_se = NaN since
there is no sampling.
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd
from scipy.linalg import lapack

from .fields import Fields
from .random_walk import MSD_COLUMNS, _bin_edges


class _Tridiag:
    """LU-factorised tridiagonal matrix (LAPACK dgttrf once, dgttrs per right-hand-side block)."""

    def __init__(self, lower, diag, upper):
        self.dl, self.d, self.du, self.du2, self.ipiv, info = lapack.dgttrf(lower, diag, upper)
        if info != 0:
            raise ValueError(f"singular tridiagonal system (dgttrf info={info}); check D >= 0 and dt")

    def solve(self, b):
        x, info = lapack.dgttrs(self.dl, self.d, self.du, self.du2, self.ipiv, b)
        if info != 0:
            raise RuntimeError(f"dgttrs failed, info={info}")
        return x


def _diffusion_operator(D, h, D_face, convention):
    """Tridiagonal (lower, diag, upper) of the FV operator m -> d2(D m)/dr2 (ito) or d/dr(D dm/dr) (fick), zero-flux walls."""
    N = D.size
    lower = np.zeros(N - 1)
    upper = np.zeros(N - 1)
    diag = np.zeros(N)
    if convention == "ito":  # face flux F_{i+1/2} = -(D_{i+1} m_{i+1} - D_i m_i)/h
        upper[:] = D[1:] / h**2
        lower[:] = D[:-1] / h**2
        diag[:-1] -= D[:-1] / h**2
        diag[1:] -= D[1:] / h**2
    else:  # F_{i+1/2} = -D_{i+1/2} (m_{i+1} - m_i)/h
        c = D_face / h**2
        upper[:] = c
        lower[:] = c
        diag[:-1] -= c
        diag[1:] -= c
    return lower, diag, upper


def solve_moments(fields: Fields, *, r0_range=(0.0, 10.0), bin_width: float = 1.0, t_max: float = 100.0,
                  dt_out: float = 1.0, h: float = 0.05, substeps: int = 4, r_max: float = 40.0,
                  convention: str = "ito", initial_velocity: str = "bin", return_timing: bool = False):
    """Solve the Fokker-Planck moment equations with a reflecting wheel and return the msd table; a numerical kernel.

    Walkers start uniformly over [r0_lo, r0_hi) in bins of bin_width. Output every dt_out s up to t_max, lag = step
    count of dt_out.

    Parameters
    ----------
    fields : Fields
        v(r) in d/s, D_rr, D_tt, D_rt in d^2/s.
    r0_range : sequence of two floats
        (r0_lo, r0_hi) of the starting r, in d.
    bin_width : float
        Width of the initial-r bins, in d (edges must be multiples of h).
    t_max : float
        Longest lag, in s.
    dt_out : float
        Output interval, in s.
    h : float
        Cell width, in d.
    substeps : int
        Time steps per dt_out.
    r_max : float
        Outer wall, in d (zero flux; put it where D ~ 0 or far beyond the spread).
    convention : str
        "ito" (d2(D P)/dr2, matches the random walk) or "fick" (d/dr(D dP/dr)).
    initial_velocity : str
        "bin" (v0 = bin mean of v(r0), as `couette analyze`) or "walker" (v0 = v(r0)): the velocity removed by the
        "initial" flow removal (see random_walk).
    return_timing : bool
        Also return the CPU seconds spent (time.process_time).

    Returns
    -------
    pandas.DataFrame or tuple
        The msd table (random_walk.MSD_COLUMNS: r_lo, r_hi in d, lag, t in s, msd_* in d^2, ...; n = 0, no
        sampling), or (table, CPU seconds) with return_timing.
    """
    if initial_velocity not in ("bin", "walker"):
        raise ValueError(f"initial_velocity must be 'bin' or 'walker', got {initial_velocity!r}")
    if convention not in ("ito", "fick"):
        raise ValueError(f"convention must be 'ito' or 'fick', got {convention!r}")
    for name, val in (("h", h), ("dt_out", dt_out), ("t_max", t_max), ("r_max", r_max)):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be > 0 and finite, got {val}")
    if int(substeps) < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps}")
    edges = _bin_edges(r0_range, bin_width)
    if edges[0] < 0 or edges[-1] > r_max:
        raise ValueError(f"r0_range must lie within [0, r_max={r_max}] d, got {r0_range}")
    N = int(round(r_max / h))
    if N < 3 or abs(N * h - r_max) > 1e-9 * r_max:
        raise ValueError(f"r_max={r_max} d must be a whole number (>= 3) of cells h={h} d")
    ie = np.round(edges / h).astype(int)
    if np.any(np.abs(ie * h - edges) > 1e-9 * max(1.0, edges.max())):
        raise ValueError(f"bin edges {edges} must be multiples of h={h} d")
    n_out = int(round(t_max / dt_out))
    if n_out < 1:
        raise ValueError(f"t_max={t_max} s must be >= dt_out={dt_out} s")
    substeps = int(substeps)

    cpu0 = time.process_time()
    r = (np.arange(N) + 0.5) * h
    rf = np.arange(1, N) * h  # interior faces
    D_rr = np.clip(np.asarray(fields.D_rr(r), float), 0, None)
    D_rr_f = np.clip(np.asarray(fields.D_rr(rf), float), 0, None)
    D_tt = np.clip(np.asarray(fields.D_tt(r), float), 0, None)
    D_rt = None if fields.D_rt is None else np.asarray(fields.D_rt(r), float)
    v = np.asarray(fields.v(r), float)
    A = _diffusion_operator(D_rr, h, D_rr_f, convention)

    # initial conditions: per bin, density w (unit mass), r0 w and v(r0) w -> columns [w | r w (| v w)]
    nb = edges.size - 1
    W = np.zeros((N, nb))
    for b in range(nb):
        W[ie[b]:ie[b + 1], b] = 1.0 / (edges[b + 1] - edges[b])
    # the v(r0)-weighted columns are needed only for the per-walker "initial" removal
    ncol = 3 if initial_velocity == "walker" else 2
    IC = np.hstack([W, r[:, None] * W, v[:, None] * W][:ncol])

    def cross(q, k):
        """-2k d(D_rt m_{k-1})/dr in FV form: flux part (zero at walls) + volume part (faces extrapolated)."""
        if D_rt is None:
            return 0.0
        if convention == "ito":
            qq = D_rt[:, None] * q
            qf = 0.5 * (qq[1:] + qq[:-1])
            G = np.vstack([np.zeros((1, q.shape[1])), k * qf, np.zeros((1, q.shape[1]))])
            Q = np.vstack([1.5 * qq[:1] - 0.5 * qq[1:2], qf, 1.5 * qq[-1:] - 0.5 * qq[-2:-1]])
            return -(np.diff(G, axis=0) + k * np.diff(Q, axis=0)) / h
        # fick: flux k D_rt m, volume -k D_rt dm/dr
        Df = 0.5 * (D_rt[1:] + D_rt[:-1])[:, None]
        qf = 0.5 * (q[1:] + q[:-1])
        G = np.vstack([np.zeros((1, q.shape[1])), k * Df * qf, np.zeros((1, q.shape[1]))])
        Q = np.vstack([1.5 * q[:1] - 0.5 * q[1:2], qf, 1.5 * q[-1:] - 0.5 * q[-2:-1]])
        return -np.diff(G, axis=0) / h - k * D_rt[:, None] * np.diff(Q, axis=0) / h

    dt = dt_out / substeps
    lower, diag, upper = A
    walker = initial_velocity == "walker"
    # advection velocity per m1 column: bin mode solves directly for X' = X - vbar_b t (v - vbar_b),
    # which avoids the cancellation <X^2> - 2 vbar t <X> + vbar^2 t^2 at small t
    vbar = h * (v[:, None] * W).sum(axis=0)  # (nb,) bin mean of v(r0), d/s
    Vsh = np.tile(v[:, None] - (0.0 if walker else vbar[None, :]), (1, ncol))

    # state: one Fortran-ordered array, column blocks [m0 | m1 | m1c | m2 | m2c] (m1c, m2c: v = 0);
    # the system is block lower triangular, so the blocks are solved in this order each step
    nc = ncol * nb
    o1, oc, o2, o2c = nc, 2 * nc, 2 * nc + 2 * nb, 2 * nc + 3 * nb
    C = 2 * nc + 4 * nb
    S = np.zeros((N, C), order="F")
    S[:, :nc] = IC
    Dtt2 = 2 * D_tt[:, None]
    quad = h * np.vstack([np.ones(N), r, r * r])  # (3, N): integrals of 1, r, r^2 times a field
    outputs = []

    src = np.zeros((N, 2 * nb + nc), order="F")
    src2 = np.empty((N, 2 * nb), order="F")
    scaled = {}

    def step_once(S, P, beta, M, dt):
        """One implicit step: backward Euler (P None, beta 1) or BDF2 (beta 2/3) with LU M."""
        comb = S if P is None else (4 * S - P) / 3
        bdt = beta * dt
        if bdt not in scaled:  # bdt-scaled source coefficients
            scaled[bdt] = (bdt * Vsh, bdt * Dtt2, 2 * bdt * Vsh[:, :nb])
        bV, bD, bV2 = scaled[bdt]
        new = np.empty_like(S, order="F")
        new[:, :nc] = M.solve(comb[:, :nc])
        m0 = new[:, :nc]
        np.multiply(bV, m0, out=src[:, :nc])  # src[:, nc:] stays 0 without D_rt
        if D_rt is not None:
            c1 = bdt * cross(m0, 1)
            src[:, :nc] += c1
            src[:, nc:] = c1[:, :2 * nb]
        np.add(src, comb[:, o1:o2], out=src)
        new[:, o1:o2] = M.solve(src)
        m1w, m1cw = new[:, o1:o1 + nb], new[:, oc:oc + nb]
        np.multiply(bD, m0[:, :nb], out=src2[:, nb:])
        np.multiply(bV2, m1w, out=src2[:, :nb])
        src2[:, :nb] += src2[:, nb:]
        if D_rt is not None:
            src2[:, :nb] += bdt * cross(m1w, 2)
            src2[:, nb:] += bdt * cross(m1cw, 2)
        np.add(src2, comb[:, o2:], out=src2)
        new[:, o2:] = M.solve(src2)
        if D_rt is None:
            src[:, nc:] = 0.0
        return new

    def lu(beta, dt):
        return _Tridiag(-beta * dt * lower, 1.0 - beta * dt * diag, -beta * dt * upper)

    # start: the first output interval with steps 4x finer (BE then BDF2), which removes most of the
    # backward-Euler start-up error from the discontinuous (bin-indicator) initial data
    fine = 4
    dtf = dt / fine
    n_fine = substeps * fine
    Mf_be, Mf = lu(1.0, dtf), lu(2.0 / 3.0, dtf)
    P = None
    saved = S if n_fine == fine else None
    for k in range(1, n_fine + 1):
        S, P = step_once(S, P, 1.0 if P is None else 2.0 / 3.0, Mf_be if P is None else Mf, dtf), S
        if k == n_fine - fine:
            saved = S
    outputs.append(quad @ S)
    M = lu(2.0 / 3.0, dt)
    P = saved  # state one coarse step back, for BDF2 at the coarse step
    for step in range(substeps + 1, n_out * substeps + 1):
        S, P = step_once(S, P, 2.0 / 3.0, M, dt), S
        if step % substeps == 0:
            outputs.append(quad @ S)
    t = dt_out * np.arange(1, n_out + 1)
    df = _table(np.array(outputs), t, edges, nb, nc, o1, oc, o2, o2c, IC, r, v, vbar, h, walker)
    cpu = time.process_time() - cpu0
    return (df, cpu) if return_timing else df


def _table(Q, t, edges, nb, nc, o1, oc, o2, o2c, IC, r, v, vbar, h, walker):
    """msd table from the stored integrals Q[lag, (1, r, r^2), column] (midpoint quadrature)."""
    T = t[:, None]
    w, rw = slice(0, nb), slice(nb, 2 * nb)
    W = IC[:, w]
    r0_mean = h * (r[:, None] * W).sum(0)
    r0_sq = h * (r[:, None] ** 2 * W).sum(0)
    mean_r = Q[:, 1, w] - r0_mean
    msd_rr = Q[:, 2, w] - 2 * Q[:, 1, nb:2 * nb] + r0_sq
    m1 = lambda k, sl: Q[:, k, o1:oc][:, sl]  # noqa: E731
    rt1 = m1(1, w) - m1(0, rw)  # <dr X1>, X1 = X (walker mode) or X - vbar t (bin mode)
    tt1, mt1 = Q[:, 0, o2:o2c], m1(0, w)
    rt_cur = Q[:, 1, oc:oc + nb] - Q[:, 0, oc + nb:oc + 2 * nb]
    tt_cur, mt_cur = Q[:, 0, o2c:], Q[:, 0, oc:oc + nb]
    vb = vbar[None, :]
    if walker:  # X1 = X: initial removal X - v(r0) t from the v(r0)-weighted columns
        cvw = slice(2 * nb, 3 * nb)
        rt_none, tt_none, mt_none = rt1, tt1, mt1
        tt_init = tt1 - 2 * T * m1(0, cvw) + T**2 * h * (v[:, None] ** 2 * W).sum(0)
        rt_init = rt1 - T * (Q[:, 1, cvw] - h * (r[:, None] * v[:, None] * W).sum(0))
        mt_init = mt1 - T * vb
    else:  # X1 = X - vbar t
        rt_init, tt_init, mt_init = rt1, tt1, mt1
        tt_none = tt1 + 2 * T * vb * mt1 + T**2 * vb**2
        rt_none = rt1 + T * vb * mean_r
        mt_none = mt1 + T * vb
    n_out = t.size
    lag = np.arange(1, n_out + 1)
    modes = (("current", tt_cur, rt_cur, mt_cur), ("initial", tt_init, rt_init, mt_init),
             ("none", tt_none, rt_none, mt_none))
    nrow = n_out * nb
    cat = lambda k: np.concatenate([m[k].T.ravel() for m in modes])  # noqa: E731
    nan = np.full(3 * nrow, np.nan)
    cols = {"r_lo": np.tile(np.repeat(edges[:-1], n_out), 3), "r_hi": np.tile(np.repeat(edges[1:], n_out), 3),
            "n": np.zeros(3 * nrow, int), "lag": np.tile(lag, 3 * nb), "t": np.tile(t, 3 * nb),
            "msd_rr": np.tile(msd_rr.T.ravel(), 3), "msd_tt": cat(1), "msd_rt": cat(2),
            "flow_removal": np.repeat(np.array([m[0] for m in modes], dtype=object), nrow),
            "msd_rr_se": nan, "msd_tt_se": nan, "msd_rt_se": nan, "mean_r": np.tile(mean_r.T.ravel(), 3),
            "mean_t": cat(3), "source": np.full(3 * nrow, "moments", dtype=object)}
    return pd.DataFrame(cols, columns=MSD_COLUMNS, copy=False)
