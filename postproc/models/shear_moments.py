"""Exact second moments of anisotropic diffusion in uniform unbounded shear (paper Eqs. 2-4) and their joint fit.

Setting: v = gamma_dot * y * x_hat with a constant diffusion tensor (D_xx, D_xy, D_yy) in d^2/s,
gamma_dot the *signed* velocity gradient dv_x/dy in 1/s, t in s. The moments are of the
displacement from the start, without removing the flow, in the frame where the starting point is
at rest (equivalently, in this project's tables: flow_removal = "initial"):

    <yy> = 2 D_yy t                                                  (Eq. 2)
    <xy> = 2 D_xy t + D_yy gamma_dot t^2                             (Eq. 3)
    <xx> = 2 D_xx t + 2 D_xy gamma_dot t^2 + (2/3) D_yy gamma_dot^2 t^3  (Eq. 4)

In this project y = r (into the bulk) and x along the wheel's motion, so with v(r) decreasing in r
the signed gradient is gamma_dot = -shear_rate < 0 (the paper's sign convention, §VI).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def uniform_shear_moments(t, D_xx: float, D_xy: float, D_yy: float, gamma_dot: float):
    """Eqs. 2-4: the raw second moments of the displacement in uniform shear at times t.

    Parameters
    ----------
    t : array_like
        Times, in s.
    D_xx, D_xy, D_yy : float
        The diffusion tensor, in d^2/s (x along the flow, y = r).
    gamma_dot : float
        The signed velocity gradient dv_x/dy, in 1/s.

    Returns
    -------
    tuple of numpy.ndarray
        (m_xx, m_xy, m_yy) in d^2, each shaped like t.
    """
    t = np.asarray(t, float)
    m_yy = 2 * D_yy * t
    m_xy = 2 * D_xy * t + D_yy * gamma_dot * t**2
    m_xx = 2 * D_xx * t + 2 * D_xy * gamma_dot * t**2 + (2.0 / 3.0) * D_yy * gamma_dot**2 * t**3
    return m_xx, m_xy, m_yy


def gaussian_moment_se(m_xx, m_xy, m_yy, n: int):
    """Standard errors of the sample second moments of n independent Gaussian displacements.

    For a zero-mean Gaussian with covariance S: var(<xx>) = 2 S_xx^2/n, var(<yy>) = 2 S_yy^2/n,
    var(<xy>) = (S_xx S_yy + S_xy^2)/n.

    Parameters
    ----------
    m_xx, m_xy, m_yy : array_like
        The moments (the covariance S), in d^2.
    n : int
        Number of independent displacements.

    Returns
    -------
    tuple of numpy.ndarray
        (se_xx, se_xy, se_yy) in d^2.
    """
    m_xx, m_xy, m_yy = (np.asarray(a, float) for a in (m_xx, m_xy, m_yy))
    return (np.sqrt(2 * m_xx**2 / n), np.sqrt((m_xx * m_yy + m_xy**2) / n), np.sqrt(2 * m_yy**2 / n))


@dataclass
class ShearFit:
    """Result of `fit_uniform_shear`: D in d^2/s, their standard errors and covariance (order xx, xy, yy).

    Parameters
    ----------
    D_xx, D_xy, D_yy : float
        The fitted tensor, in d^2/s.
    se : numpy.ndarray
        (3,) standard errors, in d^2/s.
    cov : numpy.ndarray
        (3, 3) covariance, in (d^2/s)^2.
    chi2_per_dof : float
        Weighted residual sum of squares per degree of freedom.
    """

    D_xx: float
    D_xy: float
    D_yy: float
    se: np.ndarray
    cov: np.ndarray
    chi2_per_dof: float

    @property
    def values(self) -> np.ndarray:
        """The fitted (D_xx, D_xy, D_yy) as an array, in d^2/s."""
        return np.array([self.D_xx, self.D_xy, self.D_yy])


def _design(t, gamma_dot):
    t = np.asarray(t, float)
    z = np.zeros_like(t)
    # unknowns (D_xx, D_xy, D_yy); rows: yy, xy, xx blocks
    A_yy = np.column_stack([z, z, 2 * t])
    A_xy = np.column_stack([z, 2 * t, gamma_dot * t**2])
    A_xx = np.column_stack([2 * t, 2 * gamma_dot * t**2, (2.0 / 3.0) * gamma_dot**2 * t**3])
    return A_xx, A_xy, A_yy


def fit_uniform_shear(t, m_xx, m_xy, m_yy, gamma_dot: float, se=None, n: int | None = None,
                      iterations: int = 3) -> ShearFit:
    """Joint weighted least-squares fit of (D_xx, D_xy, D_yy) to raw moments with Eqs. 2-4.

    The model is linear in D, so this is a linear least-squares problem (numpy.linalg.lstsq) over the three stacked
    equations. Weights are 1/se when `se` is given (e.g. the walk's MC errors); otherwise the Gaussian sampling
    errors of `gaussian_moment_se`, evaluated at the current model and iterated `iterations` times (n only scales
    them). Correlations between lags are ignored, so the returned errors are indicative, not exact.

    Parameters
    ----------
    t : array_like
        1-D times, all > 0 s.
    m_xx, m_xy, m_yy : array_like
        Raw moments at t, in d^2 (displacements from the start, flow not removed, frame of the start point).
    gamma_dot : float
        The signed gradient dv_x/dy, in 1/s (known, e.g. from the velocity profile).
    se : sequence of three array_like, optional
        (se_xx, se_xy, se_yy) in d^2.
    n : int, optional
        Number of displacements behind each moment (scales the Gaussian errors; default 1).
    iterations : int
        Reweighting passes without `se`.

    Returns
    -------
    ShearFit
        The fitted tensor in d^2/s with its errors.

    Raises
    ------
    ValueError
        When the arrays are not 1-D of equal length, or t has fewer than 2 times or one <= 0.
    """
    t = np.asarray(t, float)
    m = [np.asarray(a, float) for a in (m_xx, m_xy, m_yy)]
    if t.ndim != 1 or any(a.shape != t.shape for a in m):
        raise ValueError("t, m_xx, m_xy, m_yy must be 1-D arrays of equal length")
    if t.size < 2 or np.any(t <= 0):
        raise ValueError("t must hold >= 2 times, all > 0 s")
    A = np.vstack(_design(t, gamma_dot))
    b = np.concatenate(m)
    nn = n or 1
    if se is not None:
        w = 1.0 / np.concatenate([np.asarray(s, float) for s in se])
        iterations = 1
    else:
        w = 1.0 / np.concatenate(gaussian_moment_se(*m, nn))  # first pass: errors from the data
    for _ in range(iterations):
        coef, *_ = np.linalg.lstsq(A * w[:, None], b * w, rcond=None)
        if se is None:
            model = uniform_shear_moments(t, *coef, gamma_dot)
            floor = 1e-12 * max(1.0, np.abs(b).max())
            w = 1.0 / (np.concatenate(gaussian_moment_se(*model, nn)) + floor)
    Aw = A * w[:, None]
    resid = (b - A @ coef) * w
    dof = max(1, b.size - 3)
    chi2 = float(resid @ resid) / dof
    cov = np.linalg.inv(Aw.T @ Aw)
    if se is None:
        cov = cov * chi2  # scale unknown absolute errors by the residuals
    return ShearFit(D_xx=float(coef[0]), D_xy=float(coef[1]), D_yy=float(coef[2]),
                    se=np.sqrt(np.diag(cov)), cov=cov, chi2_per_dof=chi2)


def naive_diffusivity(t, m):
    """The naive estimate <m>/(2t), what a linear MSD reading gives; biased by the shear's Taylor terms.

    Parameters
    ----------
    t : array_like
        Times, in s.
    m : array_like
        Moments at t, in d^2.

    Returns
    -------
    numpy.ndarray
        D estimates, in d^2/s.
    """
    return np.asarray(m, float) / (2 * np.asarray(t, float))
