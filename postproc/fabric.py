"""Fabric tensors of contact normals: F = <n (x) n> in the local (r, theta) frame, its major axis and anisotropy.

Units: the normals' components and F are dimensionless; angles in degrees measured from r-hat toward theta-hat
(theta-hat along the wheel's motion), as the paper. Contact orientations are axial (a contact normal n and -n are
the same), so angles live in (-90, 90]. F's major-axis angle equals the axial mean 0.5 arg<exp(2 i phi)> of the
contact angles phi; its anisotropy (l1 - l2)/(l1 + l2) = |<exp(2 i phi)>|.
"""
from __future__ import annotations

import numpy as np

from .angles import wrap180


def fabric(n_r, n_t, weights=None) -> np.ndarray:
    """Fabric tensor components (F_rr, F_tt, F_rt) = sum w n (x) n / sum w over the last axis.

    Parameters
    ----------
    n_r, n_t : array_like
        Unit contact normals' components along r-hat and theta-hat (..., n), dimensionless.
    weights : array_like, optional
        Weights (..., n), e.g. force magnitudes (default 1 each).

    Returns
    -------
    numpy.ndarray
        (..., 3) F_rr, F_tt, F_rt, dimensionless; NaN where the weights sum to 0.
    """
    n_r, n_t = np.asarray(n_r, np.float64), np.asarray(n_t, np.float64)
    w = np.ones_like(n_r) if weights is None else np.asarray(weights, np.float64)
    W = w.sum(-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.stack([(w * n_r * n_r).sum(-1) / W, (w * n_t * n_t).sum(-1) / W, (w * n_r * n_t).sum(-1) / W], -1)



def fabric_angle(F) -> np.ndarray:
    """Major-axis angle of fabric tensors.

    Parameters
    ----------
    F : array_like
        (..., 3) F_rr, F_tt, F_rt.

    Returns
    -------
    numpy.ndarray
        (...) angles in degrees from r-hat toward theta-hat, in (-90, 90].
    """
    F = np.asarray(F, np.float64)
    return wrap180(0.5 * np.degrees(np.arctan2(2 * F[..., 2], F[..., 0] - F[..., 1])))



def fabric_anisotropy(F) -> np.ndarray:
    """(l1 - l2)/(l1 + l2) of fabric tensors: 0 isotropic, 1 all contacts parallel.

    Parameters
    ----------
    F : array_like
        Fabric tensors as (..., 3) arrays of their rr, tt, rt components.

    Returns
    -------
    numpy.ndarray
        (...) anisotropy, dimensionless.
    """
    F = np.asarray(F, np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.hypot(F[..., 0] - F[..., 1], 2 * F[..., 2]) / (F[..., 0] + F[..., 1])
