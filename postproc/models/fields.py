"""Mean flow and diffusivity fields over r, shared by the random walk and the moment solver.

Units: r in mean grain diameters d (distance from the wheel surface, r >= 0), time in paper
seconds, velocities in d/s, shear rates in 1/s, diffusivities in d^2/s. x is the tangential
direction (R*theta) along the wheel's motion, so the paper's v(r) > 0 decreases with r and the
local shear rate is gamma_dot(r) = -dv/dr >= 0.

The paper's random walk (section IV) ties the step lengths to the local shear rate,
L_r = c1 gamma_dot^(1/2), L_theta = c2 gamma_dot^(1/2) every tau, i.e. an Ito diffusivity
D = L^2 / (2 tau): with tau = 1 s, c1 = 0.48, c2 = 0.66 this is D_rr = 0.115 gamma_dot and
D_tt = 0.218 gamma_dot, close to the measured 0.108 and 0.223 gamma_dot (Fig. 9), so tau = 1 s is
the default step time here.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import PchipInterpolator

from .. import paper

#: Paper defaults (postproc.paper): V0 at f = 1 mHz (d/s), the fits of Fig. 2 (v/V0 = A exp(-k r) and
#: A exp(-b r - c r^2)), the walk constants of Fig. 11 (d s^(1/2)).
PAPER_V0 = paper.V0
PAPER_EXP = paper.EXP_FIT
PAPER_GAUSS = paper.GAUSS_FIT
PAPER_C1, PAPER_C2 = paper.C1, paper.C2
DEFAULT_TAU = 1.0  # s

Array = np.ndarray


def _const(value: float) -> Callable[[Array], Array]:
    return lambda r: np.full(np.shape(r), float(value))


@dataclass(frozen=True)
class Fields:
    """v(r) and the diffusivity tensor D_rr, D_tt, D_rt as vectorised callables of r (d).

    Any callable must accept a numpy array and return an array of the same shape.

    Parameters
    ----------
    v : callable
        Mean tangential velocity v(r), in d/s.
    shear_rate : callable
        gamma_dot(r) = -dv/dr, in 1/s.
    D_rr, D_tt : callable
        Diffusivities, in d^2/s.
    D_rt : callable, optional
        The r-x cross term, in d^2/s (0 if None).
    label : str
        Free text for provenance.
    fused : callable, optional
        (r, dt) -> (v in d/s, L_r, L_t in d), a faster step_fields (speed only).
    """

    v: Callable[[Array], Array]
    shear_rate: Callable[[Array], Array]
    D_rr: Callable[[Array], Array]
    D_tt: Callable[[Array], Array]
    D_rt: Callable[[Array], Array] | None = None
    label: str = ""
    fused: Callable[[Array, float], tuple] | None = None  # optional (r, dt) -> (v, L_r, L_t), speed only

    def step_fields(self, r, dt: float):
        """Velocity and step lengths L = sqrt(2 D dt) at r for a walk step dt.

        Uses `fused` when given (the paper's exponential walk needs a single exp per step).

        Parameters
        ----------
        r : array_like
            Positions, in d.
        dt : float
            Step time, in s.

        Returns
        -------
        tuple of numpy.ndarray
            (v in d/s, L_r in d, L_t in d), shaped like r.
        """
        if self.fused is not None:
            return self.fused(r, dt)
        Lr = np.sqrt(np.clip(2 * dt * np.asarray(self.D_rr(r), float), 0, None))
        Lt = np.sqrt(np.clip(2 * dt * np.asarray(self.D_tt(r), float), 0, None))
        return np.asarray(self.v(r), float), Lr, Lt

    def with_diffusivity(self, D_rr, D_tt, D_rt=None, label: str | None = None) -> Fields:
        """Same flow, new diffusivity callables.

        Parameters
        ----------
        D_rr, D_tt : callable
            New diffusivities of r (d), in d^2/s.
        D_rt : callable, optional
            New cross term, in d^2/s.
        label : str, optional
            New label (default the current one).

        Returns
        -------
        Fields
            A copy with the new diffusivities (and no `fused`).
        """
        return replace(self, D_rr=D_rr, D_tt=D_tt, D_rt=D_rt, label=label or self.label, fused=None)

    def without_flow(self) -> Fields:
        """Same diffusivities with v = 0 (used for the "current" flow removal).

        Returns
        -------
        Fields
            A copy with v and shear_rate zero and " (no flow)" added to the label.
        """
        return replace(self, v=_const(0.0), shear_rate=_const(0.0), label=self.label + " (no flow)", fused=None)


# ----------------------------------------------------------------------------- velocity profiles

def exponential_profile(V0: float = PAPER_V0, A: float = PAPER_EXP[0], k: float = PAPER_EXP[1]):
    """v(r) = V0 A exp(-k r) and gamma_dot = k v; paper Fig. 2 defaults.

    Parameters
    ----------
    V0 : float
        Wheel surface speed, in d/s (> 0).
    A : float
        Amplitude of v/V0 (dimensionless).
    k : float
        Decay rate, in 1/d (> 0).

    Returns
    -------
    tuple of callable
        (v, gamma_dot): V0 A exp(-k r) in d/s and k V0 A exp(-k r) in 1/s, callables of r in d.

    Raises
    ------
    ValueError
        V0 <= 0 or k <= 0.
    """
    _check_pos("V0", V0), _check_pos("k", k)
    return (lambda r: V0 * A * np.exp(-k * np.asarray(r, float)),
            lambda r: k * V0 * A * np.exp(-k * np.asarray(r, float)))


def gaussian_profile(V0: float = PAPER_V0, A: float = PAPER_GAUSS[0], b: float = PAPER_GAUSS[1],
                     c: float = PAPER_GAUSS[2]):
    """v(r) = V0 A exp(-b r - c r^2) and gamma_dot = (b + 2 c r) v; paper Fig. 2 gaussian fit.

    Parameters
    ----------
    V0 : float
        The wheel's surface speed (d/s, > 0).
    A : float
        v/V0 at r = 0 (dimensionless).
    b : float
        Linear coefficient, in 1/d.
    c : float
        Quadratic coefficient, in 1/d^2.

    Returns
    -------
    tuple of callable
        (v, gamma_dot) callables of r (d): the gaussian fit in d/s and (b + 2 c r) v in 1/s.

    Raises
    ------
    ValueError
        V0 <= 0.
    """
    _check_pos("V0", V0)

    def v(r):
        r = np.asarray(r, float)
        return V0 * A * np.exp(-b * r - c * r * r)

    return v, lambda r: (b + 2 * c * np.asarray(r, float)) * v(r)


def uniform_shear_profile(shear_rate: float, v_wall: float = 0.0):
    """v(r) = v_wall - shear_rate * r: uniform shear, gamma_dot = shear_rate everywhere.

    Parameters
    ----------
    shear_rate : float
        In 1/s.
    v_wall : float
        v at r = 0, in d/s.

    Returns
    -------
    tuple of callable
        v(r) (d/s), linear in r (d), and the constant gamma_dot(r) = shear_rate (1/s).
    """
    return (lambda r: v_wall - shear_rate * np.asarray(r, float)), _const(shear_rate)


def table_profile(r_mid, v_theta):
    """v(r) and gamma_dot(r) from a measured profile table.

    Interpolated with a monotone PCHIP spline (scipy) so that gamma_dot = -dv/dr is the spline's derivative and does
    not oscillate; beyond the table v is held at its end values (gamma_dot = 0 there). gamma_dot is clipped at 0 from
    below (a noisy table can locally increase).

    Parameters
    ----------
    r_mid : array_like
        Bin centres, in d.
    v_theta : array_like
        Mean tangential velocities, in d/s.

    Returns
    -------
    tuple of callable
        The spline v(r) in d/s and its clipped -dv/dr in 1/s, both of r in d.

    Raises
    ------
    ValueError
        With fewer than 2 finite rows.
    """
    r_mid = np.asarray(r_mid, float)
    v_theta = np.asarray(v_theta, float)
    ok = np.isfinite(r_mid) & np.isfinite(v_theta)
    r_mid, v_theta = r_mid[ok], v_theta[ok]
    order = np.argsort(r_mid)
    r_mid, v_theta = r_mid[order], v_theta[order]
    if r_mid.size < 2:
        raise ValueError(f"profile table needs >= 2 finite rows (r_mid, v_theta), got {r_mid.size}")
    spline = PchipInterpolator(r_mid, v_theta, extrapolate=False)
    dspline = spline.derivative()
    lo, hi = r_mid[0], r_mid[-1]

    def v(r):
        rc = np.clip(np.asarray(r, float), lo, hi)
        return spline(rc)

    def g(r):
        r = np.asarray(r, float)
        out = -dspline(np.clip(r, lo, hi))
        out = np.where((r < lo) | (r > hi), 0.0, out)
        return np.clip(out, 0.0, None)

    return v, g


def read_profile_csv(path) -> tuple[Callable, Callable]:
    """Read profile.csv into (v, gamma_dot) callables (see table_profile).

    Parameters
    ----------
    path : str or Path
        A profile.csv with columns r_mid (d) and v_theta (d/s).

    Returns
    -------
    tuple of callable
        v(r), gamma_dot(r) of table_profile (d/s, 1/s; r in d).

    Raises
    ------
    ValueError
        When the file lacks r_mid or v_theta.
    """
    df = pd.read_csv(Path(path))
    for col in ("r_mid", "v_theta"):
        if col not in df:
            raise ValueError(f"profile table {path} lacks column {col!r} (needs r_mid, v_theta)")
    return table_profile(df["r_mid"].to_numpy(), df["v_theta"].to_numpy())


# ----------------------------------------------------------------------------- field builders

def paper_walk_fields(profile: str = "exponential", V0: float = PAPER_V0, c1: float = PAPER_C1,
                      c2: float = PAPER_C2, tau: float = DEFAULT_TAU, frozen_shear_rate: float | None = None,
                      profile_csv=None) -> Fields:
    """The paper's random-walk fields: v(r) from `profile`, D_rr = c1^2 gamma_dot/(2 tau), D_tt = c2^2 gamma_dot/(2 tau).

    Parameters
    ----------
    profile : str
        "exponential" or "gaussian" (paper Fig. 2 fits scaled by V0) or "table" (from profile_csv).
    V0 : float
        Wheel surface speed, in d/s.
    c1, c2 : float
        Radial and tangential step length per sqrt(gamma_dot), in d s^1/2 (>= 0).
    tau : float
        Step time, in s (> 0).
    frozen_shear_rate : float, optional
        If given (1/s), the step lengths use this constant gamma_dot everywhere (the paper's "gamma_dot made
        uniform" check) while the walker is still advected by v(r).
    profile_csv : str or Path, optional
        A profile.csv (r_mid in d, v_theta in d/s) for profile="table".

    Returns
    -------
    Fields
        The walk's fields (v in d/s, D in d^2/s), D_rt None.

    Raises
    ------
    ValueError
        When profile is unknown, "table" lacks profile_csv, or a constant is out of range.
    """
    _check_pos("c1", c1, allow_zero=True), _check_pos("c2", c2, allow_zero=True), _check_pos("tau", tau)
    if profile == "exponential":
        v, g = exponential_profile(V0)
    elif profile == "gaussian":
        v, g = gaussian_profile(V0)
    elif profile == "table":
        if profile_csv is None:
            raise ValueError("profile 'table' needs profile_csv (a profile.csv with r_mid, v_theta)")
        v, g = read_profile_csv(profile_csv)
    else:
        raise ValueError(f"profile must be one of exponential, gaussian, table; got {profile!r}")
    gd = g if frozen_shear_rate is None else _const(frozen_shear_rate)
    a_r, a_t = c1 * c1 / (2 * tau), c2 * c2 / (2 * tau)
    fused = None
    if profile == "exponential" and frozen_shear_rate is None:
        A, k = PAPER_EXP

        def fused(r, dt):  # e = exp(-k r/2): L = sqrt(2 dt a k V0 A) e, v = V0 A e^2
            e = np.multiply(np.asarray(r, float), -0.5 * k)
            np.exp(e, out=e)
            Lr = e * np.sqrt(2 * dt * a_r * k * V0 * A)
            Lt = e * np.sqrt(2 * dt * a_t * k * V0 * A)
            np.multiply(e, e, out=e)
            e *= V0 * A
            return e, Lr, Lt

    return Fields(v=v, shear_rate=g, D_rr=lambda r: a_r * gd(r), D_tt=lambda r: a_t * gd(r), D_rt=None, fused=fused,
                  label=f"paper walk: {profile} v, c1={c1}, c2={c2}, tau={tau} s"
                        + ("" if frozen_shear_rate is None else f", frozen gamma_dot={frozen_shear_rate}"))


def uniform_shear_fields(shear_rate: float, D_xx: float, D_xy: float, D_yy: float, v_wall: float = 0.0) -> Fields:
    """Uniform shear v = v_wall - shear_rate r with a constant D: the setting of Eqs. 2-4.

    In the paper's notation y = r, so the signed gradient dv_x/dy = -shear_rate; D_xx is D_tt, D_yy is D_rr, D_xy
    is D_rt.

    Parameters
    ----------
    shear_rate : float
        In 1/s.
    D_xx, D_xy, D_yy : float
        The diffusion tensor, in d^2/s (positive semi-definite).
    v_wall : float
        v at r = 0, in d/s.

    Returns
    -------
    Fields
        Constant-D fields.

    Raises
    ------
    ValueError
        When D_xx or D_yy is negative or D is not positive semi-definite.
    """
    _check_pos("D_xx", D_xx, allow_zero=True), _check_pos("D_yy", D_yy, allow_zero=True)
    if D_xy * D_xy > D_xx * D_yy:
        raise ValueError(f"D_xy^2 must be <= D_xx D_yy (positive semi-definite D); got D_xy={D_xy}")
    v, g = uniform_shear_profile(shear_rate, v_wall)
    return Fields(v=v, shear_rate=g, D_rr=_const(D_yy), D_tt=_const(D_xx),
                  D_rt=None if D_xy == 0 else _const(D_xy),
                  label=f"uniform shear {shear_rate} 1/s, D=({D_xx}, {D_xy}, {D_yy}) d^2/s")


def table_diffusivity(r_lo, r_hi, D_rr, D_tt, D_rt=None):
    """D(r) callables from a measured diffusivity table.

    Linear interpolation between bin mid-points (numpy.interp), held constant beyond the ends; negative values are
    clipped at 0 for D_rr, D_tt.

    Parameters
    ----------
    r_lo, r_hi : array_like
        Bin edges, in d.
    D_rr, D_tt : array_like
        Diffusivities per bin, in d^2/s.
    D_rt : array_like, optional
        Cross term per bin, in d^2/s.

    Returns
    -------
    tuple
        Interpolating callables D_rr(r), D_tt(r) and D_rt(r) (None without D_rt): r in d, D in d^2/s.

    Raises
    ------
    ValueError
        When a component has no finite value.
    """
    mid = 0.5 * (np.asarray(r_lo, float) + np.asarray(r_hi, float))
    order = np.argsort(mid)
    mid = mid[order]

    def make(vals, clip):
        vals = np.asarray(vals, float)[order]
        ok = np.isfinite(vals)
        if ok.sum() < 1:
            raise ValueError("diffusivity table has no finite values")
        m, y = mid[ok], vals[ok]
        y = np.clip(y, 0, None) if clip else y
        return lambda r: np.interp(np.asarray(r, float), m, y)

    return make(D_rr, True), make(D_tt, True), (None if D_rt is None else make(D_rt, False))


def read_diffusivity_csv(path):
    """Read diffusivity.csv into D callables (see table_diffusivity).

    Parameters
    ----------
    path : str or Path
        A diffusivity.csv with r_lo, r_hi (d), D_rr, D_tt and optionally D_rt (d^2/s).

    Returns
    -------
    tuple
        The callables of table_diffusivity (r in d, D in d^2/s; D_rt None when the file has none).

    Raises
    ------
    ValueError
        When the file lacks r_lo, r_hi, D_rr or D_tt.
    """
    df = pd.read_csv(Path(path))
    for col in ("r_lo", "r_hi", "D_rr", "D_tt"):
        if col not in df:
            raise ValueError(f"diffusivity table {path} lacks column {col!r} (needs r_lo, r_hi, D_rr, D_tt)")
    return table_diffusivity(df["r_lo"], df["r_hi"], df["D_rr"], df["D_tt"],
                             df["D_rt"] if "D_rt" in df else None)


def _check_pos(name, value, allow_zero=False):
    ok = np.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'} and finite, got {value}")
