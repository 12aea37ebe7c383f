"""Synthetic photoelastic image and the paper's autocorrelation method on images of known orientation."""
import numpy as np
import pandas as pd
import pytest

from postproc import image_method as IM
from postproc import photoelastic as P
from postproc.angles import wrap180
from postproc.contacts import RunContacts


def stripes(phi_deg, shape=(200, 400), period_px=14.0, px_per_d=10.0):
    """Stripes parallel to the direction phi (deg from rows' axis = r-hat toward columns' axis = theta-hat)."""
    iy, ix = np.mgrid[0:shape[0], 0:shape[1]].astype(float)
    p = np.deg2rad(phi_deg)
    xi = ix * np.cos(p) - iy * np.sin(p)  # coordinate across the stripes
    return (np.cos(2 * np.pi * xi / period_px) > 0.3).astype(float)


@pytest.mark.parametrize("phi", [0.0, 25.0, -40.0, 60.0])
def test_stripes_angle(phi):
    C = IM.autocorrelation(stripes(phi), periodic_x=False, max_lag_px=60)
    ax = IM.principal_axis(C, px_per_d=10.0, window=5.0, threshold=0.2)
    assert abs(wrap180(ax["phi_deg"] - phi)) < 2.0
    assert ax["anisotropy"] > 0.5


def test_autocorrelation_normalised_and_isotropic_noise():
    rng = np.random.default_rng(0)
    img = rng.random((128, 256))
    C = IM.autocorrelation(img, max_lag_px=10)
    assert C.shape == (21, 21) and C[10, 10] == pytest.approx(1.0)
    assert np.abs(np.delete(C.ravel(), 10 * 21 + 10)).max() < 0.05


def test_diametral_compression_stress():
    # disk 0 squeezed along x by disks 1 (left) and 2 (right) with normal force 5
    a = 0.5
    tab = pd.DataFrame(dict(block=[0, 0], id_i=[1, 1], id_j=[2, 3], nx=[1.0, -1.0], ny=[0.0, 0.0], fn=[5.0, 5.0]))
    S = P.disk_stress(tab, 0, np.array([1, 2, 3]), np.full(3, a))
    assert S[0, 0] == pytest.approx(2 * 5.0 / (np.pi * a)) and abs(S[0, 1]) < 1e-12 and abs(S[0, 2]) < 1e-12
    assert P.stress_difference(S)[0] == pytest.approx(2 * 5.0 / (np.pi * a))
    I, C = P.photoelastic_intensity(np.array([0.0, 1.0, 2.0]), fringe_stress=4.0)
    np.testing.assert_allclose(I, [0.0, 0.5, 1.0])
    with pytest.raises(ValueError, match="fringe_stress"):
        P.photoelastic_intensity(np.ones(3), fringe_stress=-1.0)


def test_render_disks_area():
    img = P.render_disks([5.0], [5.0], [0.5], [0.8], (0, 10, 0, 10), px_per_d=20)
    assert img.max() == pytest.approx(0.8)
    assert (img > 0).sum() / 400 == pytest.approx(np.pi * 0.25, rel=0.03)


@pytest.mark.parametrize("phi,sense", [(30.0, 1), (-20.0, 1), (30.0, -1)])
def test_chains_in_lab_frame_through_unwrap(phi, sense):
    """Straight chains of stressed disks leaving the wheel at phi (deg from r-hat toward the wheel's motion),
    rendered in the lab frame, unwrapped and autocorrelated: the method returns phi."""
    Ri, a = 200.0, 0.5
    rng = np.random.default_rng(1)
    xs, ys = [], []
    p = np.deg2rad(phi)
    for th0 in np.linspace(-0.15, 0.15, 12):  # chains in a sector
        k = np.arange(0, 12)
        # local (r, s) along the chain then to the lab frame (theta-hat = sense * (-sin, cos))
        rr, ss = 0.5 + k * np.cos(p), k * np.sin(p) + rng.uniform(-0.2, 0.2)
        th = sense * (th0 + ss / Ri)
        xs.append((Ri + rr) * np.cos(th))
        ys.append((Ri + rr) * np.sin(th))
    x, y = np.concatenate(xs), np.concatenate(ys)
    ext = (Ri - 2, Ri + 14, -40, 40)
    img = P.render_disks(x, y, np.full(x.size, a * 0.98), np.ones(x.size), ext, px_per_d=10)
    # only the sector: unwrap about a centre at the origin, crop the columns of the sector
    strip = IM.unwrap(img, ext, (0.0, 0.0), Ri, 12.0, px_per_d=10, sense=sense, arc_radius=Ri)
    n = strip["image"].shape[1]
    keep = np.r_[n - 400:n, 0:400]  # theta in (-0.2, 0.2) rad
    sec = strip["image"][:, keep]
    assert sec.sum() > 100
    C = IM.autocorrelation(sec, periodic_x=False, max_lag_px=60)
    ax = IM.principal_axis(C, px_per_d=10, window=4.0, threshold=0.2)
    assert abs(wrap180(ax["phi_deg"] - phi)) < 3.0


def test_image_method_on_run_contacts():
    """Two-disk-wide radial chain in a synthetic RunContacts: strong contacts along r-hat -> image angle ~ 0."""
    Ri, a = 60.0, 0.5
    th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    k = np.arange(8)
    R = Ri + 0.5 + k[None, :] * 1.0
    x = (R * np.cos(th[:, None])).ravel()
    y = (R * np.sin(th[:, None])).ravel()
    n = x.size
    ids = np.arange(1, n + 1)
    # contacts along each radial chain
    i = (np.arange(40)[:, None] * 8 + k[None, 1:]).ravel()
    j = i - 1
    nx, ny = (x[i] - x[j]), (y[i] - y[j])
    nn = np.hypot(nx, ny)
    tab = pd.DataFrame(dict(block=0, id_i=ids[i], id_j=ids[j], nx=nx / nn, ny=ny / nn, fn=10.0))
    rc = RunContacts(table=tab, x=x[None], y=y[None], ids=ids, radius=np.full(n, a), types=np.ones(n, int),
                     times=np.zeros(1), center=(0.0, 0.0), wheel_radius=Ri, sense=1, wall_types=(3, 4),
                     flow_types=(1, 2))
    res = IM.image_method(rc, 0, r_max=8.0, px_per_d=10)
    assert abs(res["phi_deg"]) < 3.0
    assert res["strip"]["image"].shape[0] == 80


def test_fig13_renders():
    import matplotlib.pyplot as plt

    from postproc.figures import network as NP

    Ri = 20.0
    th = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    R = Ri + 0.5 + np.arange(5)[None, :]
    x, y = (R * np.cos(th[:, None])).ravel(), (R * np.sin(th[:, None])).ravel()
    n = x.size
    i = (np.arange(60)[:, None] * 5 + np.arange(1, 5)[None, :]).ravel()
    j = i - 1
    nx, ny = x[i] - x[j], y[i] - y[j]
    nn = np.hypot(nx, ny)
    tab = pd.DataFrame(dict(block=0, id_i=i + 1, id_j=j + 1, nx=nx / nn, ny=ny / nn, fn=10.0, f=10.0, n_r=1.0, n_t=0.0,
                            wall=False, strong=True, step=0, t=0.0, r=np.hypot(x[i], y[i]) - Ri))
    rc = RunContacts(table=tab, x=x[None], y=y[None], ids=np.arange(1, n + 1), radius=np.full(n, 0.5),
                     types=np.ones(n, int), times=np.zeros(1), center=(0.0, 0.0), wheel_radius=Ri, sense=1,
                     wall_types=(3, 4), flow_types=(1, 2))
    fig = NP.stress_chain_images(rc, 0, r_max=5.0)
    assert len(fig.axes) >= 3
    plt.close(fig)
