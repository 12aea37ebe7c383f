"""Cartesian positions (frames x atoms, the trajectory's length unit) -> Tracks in the cell's polar frame.

Shared by the trajectory readers (postproc.io, postproc.dump) and postproc.analysis (MDAnalysis input): geometry
checks (centre, wheel radius and diameter in the trajectory's unit; frame_dt in s; sense +1 counter-clockwise),
finite-position checks naming the frame and atoms, type selection, and the polar conversion (lengths in d).
"""
from __future__ import annotations

import numpy as np

from .tracks import Tracks


def _check_geometry(center, wheel_radius, diameter, frame_dt, sense):
    if center is None or len(center) != 2 or not np.all(np.isfinite(center)):
        raise ValueError(f"center must be two finite numbers (x y), got {center}")
    if wheel_radius is None or not (np.isfinite(wheel_radius) and wheel_radius > 0):
        raise ValueError(f"wheel_radius must be > 0 (trajectory length units), got {wheel_radius}")
    if not (diameter is not None and np.isfinite(diameter) and diameter > 0):
        raise ValueError(f"diameter must be > 0 (trajectory length units), got {diameter}")
    if frame_dt is None or not (np.isfinite(frame_dt) and frame_dt > 0):
        raise ValueError(f"frame_dt must be > 0 s, got {frame_dt}")
    if sense not in (1, -1):
        raise ValueError(f"sense must be +1 (counter-clockwise) or -1 (clockwise), got {sense}")


def _build(x, y, ids, diam, types, *, center, wheel_radius, diameter, frame_dt, sense, meta):
    _check_geometry(center, wheel_radius, diameter, frame_dt, sense)
    d = float(diameter)
    # Tracks.from_cartesian's numbers to the bit, with a cheaper unwrap (only steps across +-pi touched)
    dx, dy = _centred(x, y, center, d)
    R = np.hypot(dx, dy)
    theta = _unwrap0(np.arctan2(dy, dx))
    if sense == -1:
        theta = -theta
    del dx, dy
    R -= wheel_radius / d
    tr = Tracks(r=R, theta=theta, wheel_radius=wheel_radius / d, frame_dt=frame_dt, ids=ids,
                diameter=np.asarray(diam, np.float64) / d, meta=dict(meta or {}))
    tr.meta.update(length_unit=d)
    return tr


def _centred(x, y, center, d):
    """Positions (trajectory units, any float dtype) -> float64 offsets from the centre in d."""
    return np.asarray(x, np.float64) / d - center[0] / d, np.asarray(y, np.float64) / d - center[1] / d


def radial_range(x, y, *, center, wheel_radius, diameter) -> tuple:
    """(min, max) of r = R - R_i over the finite positions, computed exactly as the trajectory readers do.

    Parameters
    ----------
    x, y : array_like
        Cartesian positions in the trajectory's length unit.
    center : sequence of float
        The wheel centre (x, y) in the trajectory's length unit.
    wheel_radius : float
        R_i in the trajectory's length unit.
    diameter : float
        The mean grain diameter d in the trajectory's length unit.

    Returns
    -------
    tuple of float
        (r_min, r_max) in d; (NaN, NaN) when no position is finite.
    """
    d = float(diameter)
    dx, dy = _centred(x, y, center, d)
    R = np.hypot(dx, dy)
    R -= wheel_radius / d
    R = R[np.isfinite(R)]
    return (float(R.min()), float(R.max())) if R.size else (np.nan, np.nan)


def check_finite_positions(x, y, ids, path, steps=None):
    """Raise ValueError naming the first frame (and its timestep) and the grains whose position is NaN or infinite.

    In a DEM trajectory that is a blown-up integration or a corrupt file, never a gap.

    Parameters
    ----------
    x, y : numpy.ndarray
        Positions (n_frames, n_atoms), any length unit.
    ids : array_like
        Atom ids (n_atoms,).
    path : str or Path
        The trajectory file, named in the message.
    steps : array_like, optional
        Timestep of each frame (n_frames,), named in the message when given.

    Raises
    ------
    ValueError
        When any position is not finite.
    """
    bad = ~(np.isfinite(x) & np.isfinite(y))
    if not bad.any():
        return
    k = int(np.argmax(bad.any(axis=1)))
    who = np.asarray(ids)[bad[k]]
    ts = f" (timestep {int(steps[k])})" if steps is not None else ""
    raise ValueError(f"trajectory: {path}: frame {k}{ts} has non-finite positions for {who.size} grain(s), ids "
                     f"{who[:5].tolist()}{' ...' if who.size > 5 else ''}; {int(bad.any(axis=1).sum())} frame(s) "
                     "in all: the run blew up (lower time.dt_over_tc) or the file is corrupt")


def _unwrap0(p):
    """np.unwrap(p, axis=0), the same arithmetic, corrections computed only where a step reaches pi."""
    dd = np.diff(p, axis=0)
    big = ~(np.abs(dd) < np.pi)
    if not big.any():
        return p
    db = dd[big]
    ddmod = np.mod(db + np.pi, 2 * np.pi) - np.pi
    ddmod[(ddmod == -np.pi) & (db > 0)] = np.pi
    corr = np.zeros_like(dd)
    corr[big] = ddmod - db
    up = p.copy()
    up[1:] += np.cumsum(corr, axis=0)
    return up


def _type_mask(types_all, types):
    if types is None or len(types) == 0:
        return np.ones(len(types_all), dtype=bool)
    sel = np.isin(np.asarray(types_all).astype(str), [str(t) for t in types])
    if not sel.any():
        raise ValueError(f"types: none of {list(types)} present; trajectory has types "
                         f"{sorted(set(np.asarray(types_all).astype(str)))}")
    return sel
