"""Synthetic photoelastic images from contact forces (§V, Fig. 13): per-disk stress, fringe intensity, the image.

Units: lengths in d, stresses in force units per d (2D), angles in degrees from r-hat toward
theta-hat (theta-hat along the wheel's motion), image lengths in pixels with `px_per_d` pixels per d
(paper: ~20 px per d; default here 10), intensities dimensionless.

Per-disk stress (Love-Weber, compression positive): sigma_i = -(1/A_i) sum_c sym(f_c (x) l_c), with
A_i = pi a_i^2, f_c the force on i at contact c and l_c = -a_i n the branch vector from i's centre to
the contact point (n = (x_i - x_j)/|x_i - x_j|). For the dump's central forces f = f_n n this is
(a_i/A_i) sum f_n n (x) n. Principal stress difference
    Dsigma = sigma_1 - sigma_2 = sqrt((s_xx - s_yy)^2 + 4 s_xy^2).
Intensity between crossed circular polarisers (dark field): I = sin^2(pi Dsigma / C), C the
fringe stress (one full fringe per C). Our choice: C = 2 x the 90th percentile of Dsigma over the
flowing grains, so that 90% of the disks sit on the monotone first half-fringe (I rising with
Dsigma) and only the strongest disks show a second fringe, as in the paper's images at 1 mHz.
Each disk is painted uniformly with its intensity (no intra-disk fringe pattern).

The paper's image method on these images: postproc.image_method.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .contacts import RunContacts


def disk_stress(tab: pd.DataFrame, block: int, ids: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Per-disk Love-Weber stress s_xx, s_yy, s_xy in the lab frame, compression positive.

    Both disks of a contact get (a/A) f_n n (x) n (grain-tooth contacts load the grain and the tooth).

    Parameters
    ----------
    tab : pandas.DataFrame
        contacts.contact_table rows (block, id_i, id_j, nx, ny, fn; fn in sim force units).
    block : int
        The block (snapshot) to use.
    ids : numpy.ndarray
        (n_atoms,) atom ids.
    radius : numpy.ndarray
        (n_atoms,) radii, in d.

    Returns
    -------
    numpy.ndarray
        (n_atoms, 3) s_xx, s_yy, s_xy in sim force units per d (2D stress).
    """
    g = tab[tab["block"] == block]
    order = np.argsort(ids)
    ai = order[np.searchsorted(ids[order], g["id_i"].to_numpy())]
    aj = order[np.searchsorted(ids[order], g["id_j"].to_numpy())]
    nx, ny = g["nx"].to_numpy(np.float64), g["ny"].to_numpy(np.float64)
    fn = g["fn"].to_numpy(np.float64)
    a = np.asarray(radius, np.float64)
    n_atoms = len(ids)
    comp = np.stack([fn * nx * nx, fn * ny * ny, fn * nx * ny], -1)  # f_n n (x) n
    S = np.zeros((n_atoms, 3))
    for c in range(3):
        S[:, c] = (np.bincount(ai, comp[:, c], minlength=n_atoms) * (a / (np.pi * a * a))
                   + np.bincount(aj, comp[:, c], minlength=n_atoms) * (a / (np.pi * a * a)))
    return S


def stress_difference(S: np.ndarray) -> np.ndarray:
    """Principal stress difference sigma_1 - sigma_2 (>= 0) of 2D stresses.

    Parameters
    ----------
    S : array_like
        (..., 3) s_xx, s_yy, s_xy in sim force units per d.

    Returns
    -------
    numpy.ndarray
        (...) sigma_1 - sigma_2, in sim force units per d.
    """
    S = np.asarray(S, np.float64)
    return np.hypot(S[..., 0] - S[..., 1], 2 * S[..., 2])


def photoelastic_intensity(dsigma: np.ndarray, fringe_stress: float | None = None, mask=None):
    """Dark-field intensity sin^2(pi Dsigma / C) between crossed circular polarisers, and the fringe stress C used.

    Parameters
    ----------
    dsigma : numpy.ndarray
        Principal stress differences, in sim force units per d.
    fringe_stress : float, optional
        C (> 0), same units; default 2 x the 90th percentile of dsigma over `mask`.
    mask : array_like, optional
        Disks entering the default C (all if None).

    Returns
    -------
    tuple
        (intensity in [0, 1], same shape as dsigma; C as a float, sim force units per d).

    Raises
    ------
    ValueError
        When fringe_stress is not > 0.
    """
    ds = np.asarray(dsigma, np.float64)
    if fringe_stress is None:
        sel = ds if mask is None else ds[np.asarray(mask, bool)]
        sel = sel[np.isfinite(sel) & (sel > 0)]
        fringe_stress = 2 * float(np.quantile(sel, 0.9)) if sel.size else 1.0
    if not (fringe_stress > 0):
        raise ValueError(f"fringe_stress must be > 0 (force/d), got {fringe_stress}")
    return np.sin(np.pi * ds / fringe_stress) ** 2, float(fringe_stress)


def render_disks(x, y, radius, intensity, extent, px_per_d: float = 10.0) -> np.ndarray:
    """Paint disks with uniform intensity on a pixel grid, vectorised.

    Pixel (iy, ix) has centre (x0 + (ix + 0.5)/px_per_d, y0 + (iy + 0.5)/px_per_d): rows run along +y. A pixel
    belongs to a disk if its centre lies inside; where disks overlap the brighter wins.

    Parameters
    ----------
    x, y : array_like
        Disk centres, in d.
    radius : array_like
        Disk radii, in d.
    intensity : array_like
        Each disk's intensity (dimensionless).
    extent : sequence of four floats
        (x0, x1, y0, y1) of the image, in d.
    px_per_d : float
        Pixels per d (> 0).

    Returns
    -------
    numpy.ndarray
        (ny, nx) float64 image, 0 background.

    Raises
    ------
    ValueError
        Unless px_per_d > 0.
    """
    if not (px_per_d > 0):
        raise ValueError(f"px_per_d must be > 0, got {px_per_d}")
    x0, x1, y0, y1 = map(float, extent)
    nx_, ny_ = int(np.ceil((x1 - x0) * px_per_d)), int(np.ceil((y1 - y0) * px_per_d))
    img = np.zeros((ny_, nx_))
    x, y, a, I = (np.asarray(v, np.float64).ravel() for v in (x, y, radius, intensity))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(a) & np.isfinite(I)
    x, y, a, I = x[ok], y[ok], a[ok], I[ok]
    if x.size == 0:
        return img
    K = int(np.ceil(a.max() * px_per_d)) + 1
    off = np.arange(-K, K + 1)
    cx = (x - x0) * px_per_d - 0.5  # continuous pixel index of the centre
    cy = (y - y0) * px_per_d - 0.5
    ix = np.round(cx).astype(np.int64)[:, None, None] + off[None, None, :]
    iy = np.round(cy).astype(np.int64)[:, None, None] + off[None, :, None]
    inside = (ix - cx[:, None, None]) ** 2 + (iy - cy[:, None, None]) ** 2 <= (a * px_per_d)[:, None, None] ** 2
    inside &= (ix >= 0) & (ix < nx_) & (iy >= 0) & (iy < ny_)
    val = np.broadcast_to(I[:, None, None], inside.shape)[inside]
    flat = (np.broadcast_to(iy, inside.shape)[inside] * nx_ + np.broadcast_to(ix, inside.shape)[inside])
    out = img.ravel()
    np.maximum.at(out, flat, val)
    return out.reshape(ny_, nx_)


def synthetic_image(rc: RunContacts, block: int, px_per_d: float = 10.0, fringe_stress: float | None = None,
                    include_walls: bool = False) -> dict:
    """Lab-frame photoelastic image of one block of a run (module docstring).

    Teeth are painted too (dark unless include_walls, then with their stress).

    Parameters
    ----------
    rc : RunContacts
        The run's contacts and atoms (lengths in d).
    block : int
        The block (snapshot) to draw.
    px_per_d : float
        Pixels per d.
    fringe_stress : float, optional
        Fringe stress C in sim force units per d (default from the flowing grains' stresses).
    include_walls : bool
        Paint the teeth with their stress instead of dark.

    Returns
    -------
    dict
        image (ny, nx); extent (x0, x1, y0, y1) in d; px_per_d; fringe_stress (sim force units per d); dsigma
        (n_atoms,) in sim force units per d; intensity (n_atoms,) in [0, 1].

    Raises
    ------
    ValueError
        When block is not one of the run's blocks.
    """
    if not (0 <= block < len(rc.times)):
        raise ValueError(f"block must be in 0..{len(rc.times) - 1}, got {block}")
    S = disk_stress(rc.table, block, rc.ids, rc.radius)
    ds = stress_difference(S)
    flow = np.isin(rc.types, rc.flow_types)
    I, C = photoelastic_intensity(ds, fringe_stress, mask=flow)
    if not include_walls:
        I = np.where(flow, I, 0.0)
    x, y = rc.x[block], rc.y[block]
    R = np.nanmax(np.hypot(x - rc.center[0], y - rc.center[1])) + 1.0
    extent = (rc.center[0] - R, rc.center[0] + R, rc.center[1] - R, rc.center[1] + R)
    img = render_disks(x, y, rc.radius, I, extent, px_per_d)
    return dict(image=img, extent=extent, px_per_d=px_per_d, fringe_stress=C, dsigma=ds, intensity=I)
