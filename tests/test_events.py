"""Lévy tail fits on samples of known law, vortex detection on synthetic fields, `couette events` CLI."""
import argparse
import json

import numpy as np
import pandas as pd
import pytest

from postproc import events as E
from postproc import power_law_tail
from postproc import vortices as V
from postproc.tracks import Tracks


@pytest.mark.parametrize("alpha", [2.5, 3.5])
def test_power_law_exponent(alpha):
    rng = np.random.default_rng(3)
    x = 0.2 * (1 - rng.random(4000)) ** (-1 / (alpha - 1))
    res = power_law_tail.fit_power_law_tail(x, n_boot=100)
    assert abs(res["alpha"] - alpha) < 3 * res["alpha_se"] + 0.05
    assert res["power_law"] and res["ks_p"] >= 0.1 and res["z_exp"] > 0 and res["z_gauss"] > 0
    assert res["levy"] == (alpha < 3)


def test_power_law_body_below_cutoff():
    """Exponential body with a Pareto tail above 1: L_min found near 1 and alpha recovered."""
    rng = np.random.default_rng(4)
    body = rng.uniform(0.01, 1.0, 3000)
    tail = (1 - rng.random(1500)) ** (-1 / 1.6)
    res = power_law_tail.fit_power_law_tail(np.concatenate([body, tail]), n_boot=50)
    assert 0.8 < res["L_min"] < 1.3 and abs(res["alpha"] - 2.6) < 0.15


@pytest.mark.parametrize("law", ["exponential", "gaussian"])
def test_light_tails_not_power_law(law):
    rng = np.random.default_rng(5)
    x = rng.exponential(0.3, 4000) if law == "exponential" else np.abs(rng.normal(0, 0.3, 4000))
    res = power_law_tail.fit_power_law_tail(x, n_boot=100)
    assert not res["power_law"] and not res["levy"]


def test_fixed_lmin_and_small_samples():
    res = power_law_tail.fit_power_law_tail(np.full(5, 2.0))
    assert np.isnan(res["alpha"]) and res["power_law"] is False
    with pytest.raises(ValueError, match="L_min"):
        power_law_tail.fit_power_law_tail(np.arange(1.0, 200.0), L_min=0.0)


def lattice(n=40, h=1.0):
    g = (np.arange(n) - n / 2 + 0.5) * h
    X, Y = np.meshgrid(g, g)
    return X.ravel(), Y.ravel()


@pytest.mark.parametrize("sense", [1, -1])
def test_rotating_patch_is_a_vortex(sense):
    rng = np.random.default_rng(0)
    X, Y = lattice()
    ux, uy = 0.05 * rng.standard_normal((2, X.size))
    cx, cy, Rp, beta = 4.0, -3.0, 3.0, sense * 0.4  # patch rotated rigidly by 0.4 rad
    dx, dy = X - cx, Y - cy
    inside = np.hypot(dx, dy) < Rp
    ux[inside] += (np.cos(beta) - 1) * dx[inside] - np.sin(beta) * dy[inside]
    uy[inside] += np.sin(beta) * dx[inside] + (np.cos(beta) - 1) * dy[inside]
    tab, grid = V.detect_vortices(X, Y, ux, uy)
    assert len(tab) == 1
    v = tab.iloc[0]
    assert v["sense"] == sense and np.hypot(v["x"] - cx, v["y"] - cy) < 0.7
    assert 1.0 < v["radius"] < Rp + 0.5 and v["n_grains"] >= 10 and v["coherence"] > 0.9


@pytest.mark.parametrize("flow", ["uniform", "shear", "noise"])
def test_no_vortex_in_uniform_shear_or_noise(flow):
    rng = np.random.default_rng(1)
    X, Y = lattice()
    if flow == "uniform":
        ux, uy = np.full(X.size, 0.7), np.full(X.size, -0.2)
    elif flow == "shear":
        ux, uy = -0.1 * Y, np.zeros(X.size)  # omega = 0.1 > omega_min/2, Q = 0
        ux = ux - 0.15 * Y
    else:
        ux, uy = 0.05 * rng.standard_normal((2, X.size))
    tab, _ = V.detect_vortices(X, Y, ux, uy)
    assert len(tab) == 0


def _polar_tracks(n_frames=61, dt=1.0, Ri=30.0, patch=None, flow=0.0, seed=0):
    """Grains on a lattice in an annulus; optional rigid rotation of a patch (centre (r, theta), radius, rad/s)."""
    rng = np.random.default_rng(seed)
    g = np.arange(-20, 20.0) + 0.5
    X, Y = np.meshgrid(g, g)  # unit lattice in (arc length, r) of a sector, placed at r = Y + 10
    X, Y = X.ravel(), Y.ravel()
    t = np.arange(n_frames) * dt
    th0, r0 = X / (Ri + 10), Y + 10.0
    sel = (r0 > 0.5) & (r0 < 20)
    th0, r0 = th0[sel], r0[sel]
    r = np.repeat(r0[None], n_frames, 0) + 0.02 * rng.standard_normal((n_frames, r0.size))
    th = np.repeat(th0[None], n_frames, 0) + flow * t[:, None] / (Ri + r0[None]) \
        + 0.02 * rng.standard_normal((n_frames, r0.size)) / (Ri + r0[None])
    if patch is not None:
        pr, pth, prad, w = patch
        Xl, Yl = (Ri + r0) * np.cos(th0), (Ri + r0) * np.sin(th0)
        cx, cy = (Ri + pr) * np.cos(pth), (Ri + pr) * np.sin(pth)
        inside = np.hypot(Xl - cx, Yl - cy) < prad
        ang = w * t[:, None]
        dx, dy = (Xl - cx)[inside], (Yl - cy)[inside]
        xn = cx + dx * np.cos(ang) - dy * np.sin(ang)
        yn = cy + dx * np.sin(ang) + dy * np.cos(ang)
        r[:, inside] = np.hypot(xn, yn) - Ri
        th[:, inside] = np.unwrap(np.arctan2(yn, xn), axis=0)
    return Tracks(r=r, theta=th, wheel_radius=Ri, frame_dt=dt, ids=np.arange(1, r0.size + 1),
                  diameter=np.ones(r0.size))


def test_census_links_a_persistent_vortex():
    tr = _polar_tracks(patch=(10.0, 0.0, 3.0, 0.4 / 25))  # 0.4 rad per 25 s window
    det, trk = V.vortex_census(tr, window_s=25, step_s=5)
    assert len(trk) == 1
    v = trk.iloc[0]
    assert v["n_windows"] == len(range(0, 61 - 25, 5)) and v["lifetime_s"] == pytest.approx(40.0)  # 8 window starts 0..35 s, + step
    assert abs(det["r"].mean() - 10.0) < 0.7 and v["sense"] == 1
    det0, trk0 = V.vortex_census(_polar_tracks(flow=0.3), window_s=25, step_s=5)
    assert len(det0) == 0
    null = V.vortex_null_rate(tr, window_s=25, step_s=10, n_shuffle=2)
    assert null["detections_per_window"] == 1.0 and null["null_per_window"] == 0.0


def test_levy_trajectories_running_mean_and_displacements():
    rng = np.random.default_rng(2)
    n_f, Ri = 50, 30.0
    r = np.repeat(np.array([[2.5, 3.0, 4.0, 6.5]]), n_f, 0)
    jumps = (rng.random((n_f - 1, 4)) < 0.05) * 3.0
    s = np.vstack([np.zeros(4), np.cumsum(jumps, 0)])
    tr = Tracks(r=r, theta=s / (Ri + r), wheel_radius=Ri, frame_dt=1.0, ids=np.arange(1, 5), diameter=np.ones(4))
    lt = E.levy_trajectories(tr, targets=(2.5, 4.0), smooth_s=5.0)
    g = lt[lt["target_r"] == 4.0]
    assert g["grain"].iloc[0] == 2
    np.testing.assert_allclose(g["s"], s[:, 2], atol=1e-9)
    from scipy.ndimage import uniform_filter1d

    np.testing.assert_allclose(g["s_smooth"], uniform_filter1d(s[:, 2], 5, mode="nearest"), atol=1e-9)
    wd = E.window_displacements(tr, 10.0, flow_removal="none")
    assert len(wd) == 4 * 4 and np.allclose(wd["dr"], 0)
    with pytest.raises(ValueError, match="window_s"):
        E.window_displacements(tr, 100.0, flow_removal="none")


def _parser():
    from postproc import network_cli

    p = argparse.ArgumentParser()
    network_cli.add_parser(p.add_subparsers(dest="command"))
    return p


def test_events_cli_on_csv(tmp_path):
    tr = _polar_tracks(patch=(10.0, 0.0, 3.0, 0.4 / 25))
    from postproc.synthetic import to_cartesian

    x, y = to_cartesian(tr)
    f, g = np.meshgrid(np.arange(tr.n_frames), np.arange(tr.n_grains), indexing="ij")
    pd.DataFrame(dict(frame=f.ravel(), particle=g.ravel(), x=x.ravel(), y=y.ravel())).to_csv(tmp_path / "t.csv",
                                                                                             index=False)
    out = tmp_path / "ev"
    args = ["events", str(tmp_path / "t.csv"), "--center", "0", "0", "--wheel-radius", "30", "--frame-dt", "1",
            "--out", str(out), "--n-boot", "20", "--windows", "1", "5"]
    a = _parser().parse_args(args)
    assert a.func(a) == 0
    info = json.loads((out / "events.json").read_text())
    assert info["n_vortices"] == 1 and info["n_tail_fits"] == 6
    assert list(pd.read_csv(out / "levy_tails.csv").columns) == E.TAIL_COLUMNS
    a = _parser().parse_args(args[:-3] + ["--vortex-window", "0"])
    with pytest.raises(ValueError, match="vortex_window"):
        a.func(a)
    a = _parser().parse_args(args + ["--r-range", "3", "1"])
    with pytest.raises(ValueError, match="r_range"):
        a.func(a)


def test_event_figures_render():
    import matplotlib.pyplot as plt

    from postproc.figures import network as NP

    tr = _polar_tracks(patch=(10.0, 0.0, 3.0, 0.4 / 25))
    fig = NP.vortex_window(tr)
    assert "1 vortices" in fig.axes[1].get_title()
    plt.close(fig)
    fig = NP.band_edge_trajectories(tr, duration_s=None)
    assert len(fig.axes) == 3
    plt.close(fig)
