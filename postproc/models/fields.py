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

The velocity profiles the fields use: postproc.models.velocity_profiles; measured diffusivity tables:
postproc.models.diffusivity_tables.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .. import paper
from .velocity_profiles import (
    check_positive,
    constant,
    exponential_profile,
    gaussian_profile,
    read_profile_csv,
    uniform_shear_profile,
)

#: Paper defaults (postproc.paper): V0 at f = 1 mHz (d/s), the fits of Fig. 2 (v/V0 = A exp(-k r) and
#: A exp(-b r - c r^2)), the walk constants of Fig. 11 (d s^(1/2)).
PAPER_V0 = paper.V0
PAPER_EXP = paper.EXP_FIT
PAPER_GAUSS = paper.GAUSS_FIT
PAPER_C1, PAPER_C2 = paper.C1, paper.C2
DEFAULT_TAU = 1.0  # s

Array = np.ndarray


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
        return replace(self, v=constant(0.0), shear_rate=constant(0.0), label=self.label + " (no flow)", fused=None)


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
    check_positive("c1", c1, allow_zero=True), check_positive("c2", c2, allow_zero=True), check_positive("tau", tau)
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
    gd = g if frozen_shear_rate is None else constant(frozen_shear_rate)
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
    check_positive("D_xx", D_xx, allow_zero=True), check_positive("D_yy", D_yy, allow_zero=True)
    if D_xy * D_xy > D_xx * D_yy:
        raise ValueError(f"D_xy^2 must be <= D_xx D_yy (positive semi-definite D); got D_xy={D_xy}")
    v, g = uniform_shear_profile(shear_rate, v_wall)
    return Fields(v=v, shear_rate=g, D_rr=constant(D_yy), D_tt=constant(D_xx),
                  D_rt=None if D_xy == 0 else constant(D_xy),
                  label=f"uniform shear {shear_rate} 1/s, D=({D_xx}, {D_xy}, {D_yy}) d^2/s")
