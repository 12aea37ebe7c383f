"""The paper's image method (§V, Fig. 13): mean force-chain orientation from a photoelastic image.

The method: (A) lab image (postproc.photoelastic.synthetic_image); (B) polar -> cartesian unwrap, the wheel at y = 0,
y = r and x = arc length theta R_ref along the wheel's motion (each column a radial line; R_ref = R_i + r_max/2
by default, the strip's middle, which halves the unwrap's stretch across the strip); (C) 2D
autocorrelation of B minus its mean (periodic in x, zero-padded in y, normalised by the overlap
and to 1 at zero lag); the mean chain orientation is the major axis of the second-moment tensor of
the autocorrelation's central lobe (the connected region around zero lag above `threshold` within
`window` d), weighted by the autocorrelation. image_angles sets it beside the strong network's fabric angle
(postproc.forces.orientation_vs_time) block by block.

Units: lengths in d, angles in degrees from r-hat toward theta-hat (theta-hat along the wheel's motion), image
lengths in pixels with `px_per_d` pixels per d (paper: ~20 px per d; default here 10), times in paper seconds,
intensities dimensionless.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import fft as sfft
from scipy import ndimage

from .angles import wrap180
from .contacts import RunContacts
from .photoelastic import synthetic_image

IMAGE_COLUMNS = ["block", "t", "phi_image_deg", "anisotropy_image", "phi_chain_deg", "phi_chain_lo",
                 "phi_chain_hi", "n_disks", "fringe_stress"]



def unwrap(image: np.ndarray, extent, center, wheel_radius: float, r_max: float, px_per_d: float = 10.0,
           sense: int = 1, arc_radius: float | None = None) -> dict:
    """Polar to cartesian unwrap of a lab image with the wheel at y = 0 (the paper's Fig. 13B).

    Output rows iy have r = (iy + 0.5)/px_per_d in [0, r_max); columns ix arc length x = R_ref theta in
    [0, 2 pi R_ref) with theta along the wheel's motion (lab angle = sense theta). Bilinear sampling
    (scipy.ndimage.map_coordinates).

    Parameters
    ----------
    image : numpy.ndarray
        (ny, nx) lab image.
    extent : sequence of four floats
        (x0, x1, y0, y1) of the image, in d.
    center : sequence of float
        The wheel centre (x, y), in d.
    wheel_radius : float
        R_i, in d.
    r_max : float
        Width of the strip from the wheel, in d (> 0).
    px_per_d : float
        Pixels per d, of both images.
    sense : int
        +1 for a counter-clockwise wheel, -1 clockwise.
    arc_radius : float, optional
        R_ref, in d (default wheel_radius + r_max/2).

    Returns
    -------
    dict
        image (n_r, n_x); px_per_d; arc_radius (d); r (n_r,) and x (n_x,) pixel centres in d.

    Raises
    ------
    ValueError
        When r_max is not > 0.
    """
    if not (r_max > 0):
        raise ValueError(f"r_max must be > 0 d, got {r_max}")
    Rref = wheel_radius + r_max / 2 if arc_radius is None else float(arc_radius)
    n_r = int(round(r_max * px_per_d))
    n_x = int(round(2 * np.pi * Rref * px_per_d))
    r = (np.arange(n_r) + 0.5) / px_per_d
    xs = np.arange(n_x) * (2 * np.pi * Rref / n_x)
    th = sense * xs / Rref
    R = wheel_radius + r
    X = center[0] + R[:, None] * np.cos(th)[None, :]
    Y = center[1] + R[:, None] * np.sin(th)[None, :]
    x0, _, y0, _ = extent
    ci = (X - x0) * px_per_d - 0.5
    ri = (Y - y0) * px_per_d - 0.5
    out = ndimage.map_coordinates(image, [ri, ci], order=1, mode="constant", cval=0.0)
    return dict(image=out, px_per_d=px_per_d, arc_radius=Rref, r=r, x=xs)



def autocorrelation(img: np.ndarray, periodic_x: bool = True, max_lag_px: int | None = None) -> np.ndarray:
    """Normalised 2D autocorrelation C(dy, dx) of img minus its mean, C(0, 0) = 1, zero lag at the centre.

    FFT-based (scipy.fft): periodic along x (axis 1) when periodic_x (the unwrapped strip closes on itself),
    zero-padded along y with each lag divided by its number of overlapping pixels.

    Parameters
    ----------
    img : numpy.ndarray
        (ny, nx) image.
    periodic_x : bool
        Treat the image as periodic along x.
    max_lag_px : int, optional
        Largest lag kept, in pixels (default half the image's size).

    Returns
    -------
    numpy.ndarray
        (2 Ly + 1, 2 Lx + 1) autocorrelation (dimensionless) at lags |dy| <= Ly, |dx| <= Lx pixels.
    """
    a = np.asarray(img, np.float64)
    a = a - a.mean()
    ny, nx = a.shape
    py = 2 * ny
    px = nx if periodic_x else 2 * nx
    F = sfft.rfft2(a, s=(py, px))
    c = sfft.irfft2(F * np.conj(F), s=(py, px))
    ones = sfft.rfft2(np.ones_like(a), s=(py, px))
    cnt = np.rint(sfft.irfft2(ones * np.conj(ones), s=(py, px)))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(cnt > 0.5, c / np.maximum(cnt, 1), 0.0)
    c = sfft.fftshift(c)
    cy, cx = py // 2, px // 2
    Ly = ny // 2 if max_lag_px is None else min(int(max_lag_px), ny - 1)
    Lx = nx // 2 if max_lag_px is None else min(int(max_lag_px), nx // 2 if periodic_x else nx - 1)
    c = c[cy - Ly:cy + Ly + 1, cx - Lx:cx + Lx + 1]
    z = c[Ly, Lx]
    return c / z if z > 0 else c



def principal_axis(C: np.ndarray, px_per_d: float = 10.0, window: float = 4.0, threshold: float = 0.2) -> dict:
    """Orientation of an autocorrelation's central lobe (rows = r-hat, columns = theta-hat).

    The lobe is the connected set of lags around zero with C > threshold within `window` of zero lag.

    Parameters
    ----------
    C : numpy.ndarray
        Centred autocorrelation (odd sizes, zero lag in the middle).
    px_per_d : float
        Pixels per d of the image it was computed from.
    window : float
        Radius of the disk of lags considered, in d.
    threshold : float
        Autocorrelation level bounding the lobe (dimensionless).

    Returns
    -------
    dict
        phi_deg (major-axis angle in degrees from r-hat (rows) toward theta-hat (columns), in (-90, 90]; NaN
        without a lobe), anisotropy ((l1 - l2)/(l1 + l2) of the C-weighted second moments), n_px (the lobe's size
        in pixels).
    """
    C = np.asarray(C, np.float64)
    Ly, Lx = C.shape[0] // 2, C.shape[1] // 2
    dy = (np.arange(C.shape[0]) - Ly)[:, None] / px_per_d
    dx = (np.arange(C.shape[1]) - Lx)[None, :] / px_per_d
    inside = dy ** 2 + dx ** 2 <= window ** 2
    lab, _ = ndimage.label((C > threshold) & inside)
    lobe = lab == lab[Ly, Lx]
    if lab[Ly, Lx] == 0:
        return dict(phi_deg=np.nan, anisotropy=np.nan, n_px=0)
    w = np.where(lobe, C, 0.0)
    Myy, Mxx, Mxy = (w * dy * dy).sum(), (w * dx * dx).sum(), (w * dx * dy).sum()
    phi = float(wrap180(0.5 * np.degrees(np.arctan2(2 * Mxy, Myy - Mxx))))
    an = float(np.hypot(Myy - Mxx, 2 * Mxy) / (Myy + Mxx))
    return dict(phi_deg=phi, anisotropy=an, n_px=int(lobe.sum()))



def image_method(rc: RunContacts, block: int, r_max: float | None = None, px_per_d: float = 10.0,
                 fringe_stress: float | None = None, window: float = 4.0, threshold: float = 0.2,
                 arc_radius: float | None = None) -> dict:
    """The paper's method on one block: synthetic image, unwrap, autocorrelation, principal axis.

    Parameters
    ----------
    rc : RunContacts
        Contacts with geometry and every atom at each block (lengths in d).
    block : int
        Index of the contact snapshot analysed.
    r_max : float, optional
        Strip width from the wheel, in d (default up to the outermost flowing grain, the cell's gap).
    px_per_d : float
        Pixels per d.
    fringe_stress : float, optional
        Fringe stress C in sim force units per d (default from the stresses).
    window : float
        Radius of the autocorrelation lags considered, in d.
    threshold : float
        Autocorrelation level bounding the central lobe.
    arc_radius : float, optional
        R_ref of the unwrap, in d (default R_i + r_max/2).

    Returns
    -------
    dict
        phi_deg (degrees from r-hat toward theta-hat), anisotropy, lab (synthetic_image dict), strip (unwrap dict),
        acf (autocorrelation), acf_px_per_d, r_max (d).
    """
    lab = synthetic_image(rc, block, px_per_d, fringe_stress)
    if r_max is None:
        flow = np.isin(rc.types, rc.flow_types)
        R = np.hypot(rc.x[block, flow] - rc.center[0], rc.y[block, flow] - rc.center[1])
        r_max = float(np.nanmax(R) - rc.wheel_radius)
    strip = unwrap(lab["image"], lab["extent"], rc.center, rc.wheel_radius, r_max, px_per_d, rc.sense, arc_radius)
    L = int(np.ceil(max(window, 1.0) * 1.5 * px_per_d))
    acf = autocorrelation(strip["image"], periodic_x=True, max_lag_px=L)
    ax = principal_axis(acf, px_per_d, window, threshold)
    return dict(phi_deg=ax["phi_deg"], anisotropy=ax["anisotropy"], lab=lab, strip=strip, acf=acf,
                acf_px_per_d=px_per_d, r_max=r_max)



def image_angles(rc: RunContacts, chains_t: pd.DataFrame | None = None, **kw) -> pd.DataFrame:
    """Image-method angle per block next to the strong-network fabric angle.

    Parameters
    ----------
    rc : RunContacts
        The run's contacts and atoms (lengths in d).
    chains_t : pandas.DataFrame, optional
        forces.orientation_vs_time table of the same run (computed when None).
    **kw : dict
        Further keyword arguments of image_method.

    Returns
    -------
    pandas.DataFrame
        IMAGE_COLUMNS, one row per block: block, t (s), phi_image_deg, anisotropy_image, phi_chain_deg,
        phi_chain_lo, phi_chain_hi (deg from r-hat toward theta-hat), n_disks, fringe_stress (sim force units per d).
    """
    from .forces import orientation_vs_time

    if chains_t is None:
        chains_t = orientation_vs_time(rc.table)
    ct = chains_t.set_index("block")
    rows = []
    for b in range(len(rc.times)):
        res = image_method(rc, b, **kw)
        row = dict(block=b, t=float(rc.times[b]), phi_image_deg=res["phi_deg"], anisotropy_image=res["anisotropy"],
                   n_disks=int(np.isin(rc.types, rc.flow_types).sum()), fringe_stress=res["lab"]["fringe_stress"])
        for src, dst in (("phi_deg", "phi_chain_deg"), ("phi_lo", "phi_chain_lo"), ("phi_hi", "phi_chain_hi")):
            row[dst] = float(ct[src].get(b, np.nan)) if b in ct.index else np.nan
        rows.append(row)
    return pd.DataFrame(rows, columns=IMAGE_COLUMNS)
