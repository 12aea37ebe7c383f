"""Mean tangential velocity profiles v(r) and their shear rates gamma_dot(r) = -dv/dr, as callables of r.

Analytic profiles (the paper's Fig. 2 exponential and gaussian fits, uniform shear) and a measured profile table
(profile.csv) interpolated by a monotone spline; used by postproc.models.fields to build the walk's fields.

Units: r in mean grain diameters d (distance from the wheel surface, r >= 0), v in d/s on the paper's clock,
gamma_dot in 1/s. The paper's defaults come from postproc.paper (V0 at f = 1 mHz, the Fig. 2 fit constants).
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import PchipInterpolator

from .. import paper

Array = np.ndarray


def constant(value: float) -> Callable[[Array], Array]:
    """A field of r that is `value` everywhere (a constant shear rate, diffusivity or v = 0).

    Parameters
    ----------
    value : float
        The field's value, in its own units (1/s, d^2/s or d/s).

    Returns
    -------
    callable
        r (array, d) -> an array shaped like r, filled with value.
    """
    return lambda r: np.full(np.shape(r), float(value))


def check_positive(name: str, value: float, allow_zero: bool = False) -> None:
    """Raise ValueError unless a model constant is finite and > 0 (>= 0 with allow_zero).

    Parameters
    ----------
    name : str
        The constant's name, for the message.
    value : float
        Its value, in its own units.
    allow_zero : bool
        Whether 0 is allowed.

    Raises
    ------
    ValueError
        When value is not finite or out of range.
    """
    ok = np.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'} and finite, got {value}")


def exponential_profile(V0: float = paper.V0, A: float = paper.EXP_FIT[0], k: float = paper.EXP_FIT[1]):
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
    check_positive("V0", V0), check_positive("k", k)
    return (lambda r: V0 * A * np.exp(-k * np.asarray(r, float)),
            lambda r: k * V0 * A * np.exp(-k * np.asarray(r, float)))


def gaussian_profile(V0: float = paper.V0, A: float = paper.GAUSS_FIT[0], b: float = paper.GAUSS_FIT[1],
                     c: float = paper.GAUSS_FIT[2]):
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
    check_positive("V0", V0)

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
    return (lambda r: v_wall - shear_rate * np.asarray(r, float)), constant(shear_rate)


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
