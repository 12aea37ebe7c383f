"""Synthetic trajectories with exactly known transport, for tests and benchmarks.

Units: lengths in d, times in s. Grains random-walk in the local (r-hat, theta-hat) frame with a
constant diffusion tensor D = [[D_rr, D_rt], [D_rt, D_tt]] (d^2/s), on top of a mean tangential
flow v(r) (d/s), with an optional Ornstein-Uhlenbeck velocity instead of white steps.
"""
from __future__ import annotations

import numpy as np

from .tracks import Tracks


def tensor_from_axes(d_min: float, d_max: float, phi_min_deg: float) -> np.ndarray:
    """Diffusion tensor in (r, theta) with its minimum d_min along phi_min and its maximum d_max across it.

    Parameters
    ----------
    d_min, d_max : float
        The tensor's eigenvalues, in d^2/s.
    phi_min_deg : float
        Direction of the minor axis, in degrees from r-hat toward theta-hat.

    Returns
    -------
    numpy.ndarray
        (2, 2) tensor [[D_rr, D_rt], [D_rt, D_tt]] in d^2/s.
    """
    p = np.deg2rad(phi_min_deg)
    e1 = np.array([np.cos(p), np.sin(p)])
    e2 = np.array([-np.sin(p), np.cos(p)])
    return d_min * np.outer(e1, e1) + d_max * np.outer(e2, e2)


def random_walk(n_grains=200, n_frames=400, frame_dt=0.5, D=((0.1, 0.0), (0.0, 0.2)), wheel_radius=40.0,
                r_range=(2.0, 12.0), v_profile=None, seed=0, ou_tau=None, flow_at: str = "start") -> Tracks:
    """Tracks of grains stepping with covariance 2 D dt per frame (white) plus the mean flow v_profile(r) dt.

    With ou_tau the per-frame velocity is an AR(1) (discretised Ornstein-Uhlenbeck) process with correlation time
    ou_tau and stationary covariance D / ou_tau, so the long-time diffusivity is D (up to O((dt/tau)^2)). Radial
    positions are not confined. theta is unwrapped, along the flow.

    Parameters
    ----------
    n_grains : int
        Number of grains.
    n_frames : int
        Number of frames.
    frame_dt : float
        Time between frames, in s.
    D : array_like
        (2, 2) diffusion tensor [[D_rr, D_rt], [D_rt, D_tt]] in d^2/s.
    wheel_radius : float
        R_i in d.
    r_range : sequence of two floats
        Range of the uniform starting r, in d.
    v_profile : callable, optional
        Mean tangential velocity v(r) in d/s, r in d (default no flow).
    seed : int
        Seed of the random generator.
    ou_tau : float, optional
        Velocity correlation time in s; None for white steps.
    flow_at : str
        "start" evaluates v_profile at the step's initial r; "mid" at its midpoint r, the convention of the
        analysis's flow removal (postproc.msd), so that with shear no spurious D_rt of order v'(r) D_rr dt appears.

    Returns
    -------
    Tracks
        r in d, theta in rad, frame_dt in s, unit diameters; meta holds D.

    Raises
    ------
    ValueError
        When flow_at is neither "start" nor "mid".
    """
    if flow_at not in ("start", "mid"):
        raise ValueError(f"flow_at must be 'start' or 'mid'; got {flow_at!r}")
    rng = np.random.default_rng(seed)
    D = np.asarray(D, dtype=np.float64)
    L = np.linalg.cholesky(D + 1e-300 * np.eye(2)) if np.all(np.linalg.eigvalsh(D) > 0) else None
    shape = (n_frames - 1, n_grains)
    z = rng.standard_normal(shape + (2,))
    if L is None:
        w, V = np.linalg.eigh(D)
        L = V * np.sqrt(np.clip(w, 0, None))
    if ou_tau is None:
        st = np.sqrt(2 * frame_dt) * z @ L.T  # covariance 2 D dt
    else:
        a = np.exp(-frame_dt / ou_tau)
        vel = np.empty_like(z)
        sig = z @ L.T / np.sqrt(ou_tau)  # covariance D / tau
        vel[0] = sig[0]
        k = np.sqrt(1 - a * a)
        for i in range(1, shape[0]):
            vel[i] = a * vel[i - 1] + k * sig[i]
        st = vel * frame_dt
    r = np.empty((n_frames, n_grains))
    s_th = np.empty((n_frames, n_grains))
    r[0] = rng.uniform(*r_range, n_grains)
    s_th[0] = rng.uniform(-np.pi, np.pi, n_grains)
    for k in range(n_frames - 1):
        r_new = r[k] + st[k, :, 0]
        flow = 0.0 if v_profile is None else v_profile(r[k] if flow_at == "start" else 0.5 * (r[k] + r_new))
        R_mid = 0.5 * (r[k] + wheel_radius + r_new + wheel_radius)
        s_th[k + 1] = s_th[k] + (st[k, :, 1] + flow * frame_dt) / R_mid
        r[k + 1] = r_new
    return Tracks(r=r, theta=s_th, wheel_radius=wheel_radius, frame_dt=frame_dt, ids=np.arange(1, n_grains + 1),
                  diameter=np.ones(n_grains), meta=dict(source="synthetic", D=D.tolist()))


def to_cartesian(tracks: Tracks, center=(0.0, 0.0), sense=1):
    """Cartesian positions of tracks about `center`.

    Parameters
    ----------
    tracks : Tracks
        Grain trajectories (r in d, theta in rad).
    center : sequence of float
        The wheel centre (x, y) in d.
    sense : int
        +1 for a counter-clockwise wheel, -1 clockwise.

    Returns
    -------
    tuple of numpy.ndarray
        (x, y), each (n_frames, n_grains), in d.
    """
    R = tracks.R
    ang = sense * tracks.theta
    return center[0] + R * np.cos(ang), center[1] + R * np.sin(ang)
