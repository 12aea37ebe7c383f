"""Synthetic photoelastic images from contact forces and the paper's image method (§V, Fig. 13).

Units: lengths in d, stresses in force units per d (2D), angles in degrees from r-hat toward
theta-hat (theta-hat along the wheel's motion), image lengths in pixels with `px_per_d` pixels per d
(paper: ~20 px per d; default here 10).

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

The paper's method: (A) lab image; (B) polar -> cartesian unwrap, the wheel at y = 0, y = r and x =
arc length theta R_ref along the wheel's motion (each column a radial line; R_ref = R_i + r_max/2
by default, the strip's middle, which halves the unwrap's stretch across the strip); (C) 2D
autocorrelation of B minus its mean (periodic in x, zero-padded in y, normalised by the overlap
and to 1 at zero lag); the mean chain orientation is the major axis of the second-moment tensor of
the autocorrelation's central lobe (the connected region around zero lag above `threshold` within
`window` d), weighted by the autocorrelation.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import fft as sfft
from scipy import ndimage

from .angles import wrap180
from .contacts import RunContacts

IMAGE_COLUMNS = ["block", "t", "phi_image_deg", "anisotropy_image", "phi_chain_deg", "phi_chain_lo",
                 "phi_chain_hi", "n_disks", "fringe_stress"]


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
