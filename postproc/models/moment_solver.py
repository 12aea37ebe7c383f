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
    """Solve the moment equations and return the msd table (DataFrame, columns random_walk.MSD_COLUMNS).

    fields: v(r) in d/s, D_rr, D_tt, D_rt in d^2/s. Walkers start uniformly over [r0_lo, r0_hi) in
    bins of bin_width (d). Output every dt_out s up to t_max (s), lag = step count of dt_out.
    h: cell width (d); bin edges must be multiples of h. substeps: time steps per dt_out.
    r_max: outer wall (d, zero flux; put it where D ~ 0 or far beyond the spread).
    convention: "ito" (matches the random walk) or "fick".
    initial_velocity: "bin" (v0 = bin mean of v(r0), as `couette analyze`) or "walker" (v0 = v(r0)),
    the velocity removed by the "initial" flow removal (see random_walk).
    return_timing: also return the CPU seconds (time.process_time).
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

    # initial conditions: per bin, density w (unit mass), r0 w and v(r0) w  -> columns [w | r w | v w]
    nb = edges.size - 1
    W = np.zeros((N, nb))
    for b in range(nb):
        W[ie[b]:ie[b + 1], b] = 1.0 / (edges[b + 1] - edges[b])
    # the v(r0)-weighted columns are needed only for the per-walker "initial" removal
    ncol = 3 if initial_velocity == "walker" else 2
    IC = np.hstack([W, r[:, None] * W, v[:, None] * W][:ncol])
    cw, crw, cvw = slice(0, nb), slice(nb, 2 * nb), slice(2 * nb, 3 * nb)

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
    lu = {}

    def factor(beta):
        if beta not in lu:
            lu[beta] = _Tridiag(-beta * dt * lower, 1.0 - beta * dt * diag, -beta * dt * upper)
        return lu[beta]

    # state, three Fortran-ordered blocks solved in sequence (block lower-triangular system):
    #   S0 = m0 for the columns [w | r w (| v w)];  S1 = [m1 (w, rw(, vw)) | m1 with v = 0 (w, rw)];
    #   S2 = [m2 (w) | m2 with v = 0 (w)]
    nc = ncol * nb
    S = [np.asfortranarray(IC), np.zeros((N, nc + 2 * nb), order="F"), np.zeros((N, 2 * nb), order="F")]
    prev = None
    vv, Dtt2 = v[:, None], 2 * D_tt[:, None]
    rows = []
    n_steps = n_out * substeps
    for step in range(1, n_steps + 1):
        if prev is None:  # backward Euler start
            beta, comb = 1.0, S
        else:  # BDF2
            beta = 2.0 / 3.0
            comb = [(4 * a - b) / 3 for a, b in zip(S, prev)]
        M = factor(beta)
        bdt = beta * dt
        m0 = M.solve(np.asfortranarray(comb[0]))
        src1 = np.empty((N, nc + 2 * nb), order="F")
        src1[:, :nc] = vv * m0
        src1[:, nc:] = 0.0
        if D_rt is not None:
            c1 = cross(m0, 1)
            src1[:, :nc] += c1
            src1[:, nc:] += c1[:, :2 * nb]
        m1all = M.solve(comb[1] + bdt * src1)
        m1, m1c = m1all[:, :nc], m1all[:, nc:]
        src2 = np.empty((N, 2 * nb), order="F")
        src2[:, :nb] = 2 * vv * m1[:, cw] + Dtt2 * m0[:, cw]
        src2[:, nb:] = Dtt2 * m0[:, cw]
        if D_rt is not None:
            src2[:, :nb] += cross(m1[:, cw], 2)
            src2[:, nb:] += cross(m1c[:, :nb], 2)
        m2all = M.solve(comb[2] + bdt * src2)
        prev, S = S, [m0, m1all, m2all]
        state = {"m0": m0, "m1": m1, "m2": m2all[:, :nb], "m1c": m1c, "m2c": m2all[:, nb:]}
        if step % substeps == 0:
            lag = step // substeps
            rows.extend(_functionals(state, r, v, IC, h, lag, lag * dt_out, edges, cw, crw, cvw, initial_velocity))
    cpu = time.process_time() - cpu0
    df = pd.DataFrame(rows, columns=MSD_COLUMNS)
    df = df.sort_values(["flow_removal", "r_lo", "lag"], kind="stable").reset_index(drop=True)
    return (df, cpu) if return_timing else df


def _take(x, sl):
    return x if np.isscalar(x) else x[:, sl]


def _functionals(s, r, v, IC, h, lag, t, edges, cw, crw, cvw, initial_velocity):
    """Moments per bin from the moment fields (midpoint quadrature, so <(r - r0)^2> = 0 at t = 0)."""
    I = lambda f: h * f.sum(axis=0)  # noqa: E731
    rr = r[:, None]
    m0, m1, m2, m1c, m2c = s["m0"], s["m1"], s["m2"], s["m1c"], s["m2c"]
    W = IC[:, cw]
    r0_mean = I(rr * W)
    mean_r = I(rr * m0[:, cw]) - r0_mean
    msd_rr = I(rr**2 * m0[:, cw]) - 2 * I(rr * m0[:, crw]) + I(rr**2 * W)
    nb = W.shape[1]
    # none
    rt_none = I(rr * m1[:, cw]) - I(m1[:, crw])
    tt_none = I(m2)
    mt_none = I(m1[:, cw])
    # initial: X - v0 t, v0 = v(r0) per walker or its bin mean
    v0_mean = I(v[:, None] * W)
    if initial_velocity == "walker":
        tt_init = tt_none - 2 * t * I(m1[:, cvw]) + t**2 * I(v[:, None] ** 2 * W)
        rt_init = rt_none - t * (I(rr * m0[:, cvw]) - I(rr * v[:, None] * W))
    else:
        tt_init = tt_none - 2 * t * v0_mean * mt_none + t**2 * v0_mean**2
        rt_init = rt_none - t * v0_mean * mean_r
    mt_init = mt_none - t * v0_mean
    # current: v = 0 system
    rt_cur = I(rr * m1c[:, :nb]) - I(m1c[:, nb:2 * nb])
    tt_cur = I(m2c)
    mt_cur = I(m1c[:, :nb])
    out = []
    for mode, tt, rt, mt in (("none", tt_none, rt_none, mt_none), ("initial", tt_init, rt_init, mt_init),
                             ("current", tt_cur, rt_cur, mt_cur)):
        for b in range(nb):
            out.append((edges[b], edges[b + 1], 0, lag, t, msd_rr[b], tt[b], rt[b], mode,
                        np.nan, np.nan, np.nan, mean_r[b], mt[b], "moments"))
    return out
