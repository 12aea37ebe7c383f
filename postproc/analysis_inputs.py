"""The analysis API's inputs: Tracks, an MDAnalysis Universe / AtomGroup, or a postproc.streaming source of grain
chunks, each read as a streaming source (lengths in d from the wheel surface, t in s)."""
from __future__ import annotations

import numpy as np

from . import streaming
from .tracks import Tracks


def as_tracks(obj, *, center=None, wheel_radius=None, frame_dt=None, diameter: float = 1.0, sense: int = 1) -> Tracks:
    """Tracks from Tracks (returned as is) or an MDAnalysis Universe / AtomGroup (every frame of its trajectory).

    Parameters
    ----------
    obj : Tracks or MDAnalysis Universe / AtomGroup
        The input.
    center : (float, float) or None
        Wheel centre (x, y), the Universe's length units.
    wheel_radius : float or None
        R_i, the Universe's length units.
    frame_dt : float or None
        Time between frames, s.
    diameter : float
        The mean grain diameter d the lengths are divided by, the Universe's length units.
    sense : int
        +1 for a counter-clockwise wheel, -1 clockwise.

    Returns
    -------
    Tracks
        Polar tracks (r in d, theta in rad, frame_dt in s).
    """
    if isinstance(obj, Tracks):
        return obj
    atoms = getattr(obj, "atoms", None)
    if atoms is None or not hasattr(atoms, "universe"):
        raise TypeError(f"expected Tracks or an MDAnalysis Universe/AtomGroup, got {type(obj).__name__}")
    from .cartesian import _build, check_finite_positions

    pos = atoms.universe.trajectory.timeseries(atomgroup=atoms, order="fac")  # frames x atoms x 3
    check_finite_positions(pos[:, :, 0], pos[:, :, 1], atoms.ids, str(atoms.universe.trajectory.filename))
    return _build(pos[:, :, 0], pos[:, :, 1], atoms.ids, np.full(len(atoms), np.nan), None,
                  center=None if center is None else [float(c) for c in center], wheel_radius=wheel_radius,
                  diameter=diameter, frame_dt=frame_dt, sense=sense,
                  meta=dict(source=str(atoms.universe.trajectory.filename), format="mdanalysis"))


def as_source(obj, *, chunk_bytes: float | None = None, **geometry):
    """A grain-chunk source (postproc.streaming) from a source (as is), Tracks, or a Universe / AtomGroup.

    Parameters
    ----------
    obj : streaming source, Tracks, or MDAnalysis Universe / AtomGroup
        The input (a Universe is read into Tracks by as_tracks with `geometry`).
    chunk_bytes : float or None
        Working memory per grain chunk, bytes (None keeps the source's).
    **geometry : dict
        as_tracks's center, wheel_radius, frame_dt, diameter, sense.

    Returns
    -------
    TracksSource or DCDSource
        The source.
    """
    if isinstance(obj, streaming._Source):
        return streaming.as_source(obj, chunk_bytes)
    return streaming.as_source(as_tracks(obj, **geometry), chunk_bytes)
