"""benchmarks/phi_min_caging.py: φ_min over the diffusive bins recovers a known tensor's angle; caged bins are cut.

Synthetic band: walkers near the wheel diffuse with a known tensor (φ_min = 5.65°); farther out grains rattle in
Ornstein-Uhlenbeck cages (relaxation 10 s, so their MSD over the 5-30 s fit window grows as ~t^0.5) elongated
along +45°, whose slope tensor puts "φ_min" near -45°. The full analysis (postproc.analyze) makes the tables.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from benchmark_scripts import load

from postproc import analyze as pan
from postproc.angles import phi_min_exact
from postproc.synthetic import random_walk
from postproc.tracks import Tracks

pc = load("phi_min_caging")
R_I = 40.0
D_WALK = np.array([[0.005, -0.002], [-0.002, 0.025]])  # d^2/s
PHI_TRUE = float(phi_min_exact(0.005, 0.025, -0.002))


def _caged(n_grains, n_frames, frame_dt, tau, seed, r_range=(9.2, 11.8)):
    """Grains in OU cages: stationary covariance along +45° (0.02 d^2) and -45° (0.004 d^2), relaxation tau s."""
    rng = np.random.default_rng(seed)
    c45, s45 = np.cos(np.pi / 4), np.sin(np.pi / 4)
    rot = np.array([[c45, -s45], [s45, c45]])
    cov = rot @ np.diag([0.02, 0.004]) @ rot.T
    L = np.linalg.cholesky(cov)
    a = np.exp(-frame_dt / tau)
    x = np.empty((n_frames, n_grains, 2))
    x[0] = rng.standard_normal((n_grains, 2)) @ L.T
    for k in range(1, n_frames):  # AR(1) over frames (vectorised over grains)
        x[k] = a * x[k - 1] + np.sqrt(1 - a * a) * (rng.standard_normal((n_grains, 2)) @ L.T)
    r0 = rng.uniform(*r_range, n_grains)
    th0 = rng.uniform(0, 2 * np.pi, n_grains)
    r = r0 + x[..., 0]
    return r, th0 + x[..., 1] / (R_I + r0)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    T, dt = 121, 1.0
    walk = random_walk(n_grains=500, n_frames=T, frame_dt=dt, D=D_WALK, wheel_radius=R_I, r_range=(3.5, 6.5),
                       seed=3)
    r_c, th_c = _caged(500, T, dt, tau=10.0, seed=4)
    tr = Tracks(r=np.hstack([walk.r, r_c]), theta=np.hstack([walk.theta, th_c]), wheel_radius=R_I, frame_dt=dt,
                ids=np.arange(1000), diameter=np.ones(1000))
    tabs = pan.analyze(tr, str(tmp_path_factory.mktemp("caging")), n_boot=50)
    return tabs["diffusivity"], tabs["phi_min"]


def test_diffusive_bins_recover_the_tensor_angle_and_the_cages_are_cut(tables):
    diff, phi = tables
    row = pc.caging_row(diff, phi, {}, alpha_min=0.8)
    assert row["r_caged"] in (8.0, 9.0)  # the walkers reach ~8 d; the cages start at 9 d
    assert row["phi_diffusive"] == pytest.approx(PHI_TRUE, abs=3.0)
    assert row["alpha_rr_caged"] < 0.7
    assert row["rt_over_rr_diffusive"] == pytest.approx(D_WALK[0, 1] / D_WALK[0, 0], abs=0.15)  # -0.4
    assert row["rt_over_rr_caged"] > 0  # the cage along +45 deg
    assert row["phi_all"] < PHI_TRUE - 10.0  # the headline's mean is pulled toward the cages' -45°
    far = phi[phi["r_lo"].between(9.0, 11.0)]  # the cages (12 d holds a few stragglers)
    assert far["phi_min_deg"].between(-60, -30).all()


def test_a_bin_past_the_first_caged_one_is_not_diffusive_even_with_alpha_one():
    """The ring's boundary layer: alpha back near 1 beyond the cages is left out (it is not the band)."""
    r = np.arange(3.0, 12.0)
    alpha = np.where(r < 6, 1.0, 0.55)
    alpha[-1] = 0.95
    diff = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, D_rr=1.0, D_tt=np.where(r < 6, 3.0, 0.6), D_rt=0.1,
                             alpha_rr=alpha, alpha_tt=alpha))
    phi = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, phi_min_deg=np.where(r < 6, 2.0, -60.0)))
    phi.loc[phi.r_lo == 11.0, "phi_min_deg"] = 77.0
    row = pc.caging_row(diff, phi, {"ring_radius": 52.0, "wheel_radius": 40.0}, alpha_min=0.8)
    assert row["r_caged"] == 6.0 and row["n_diffusive"] == 3 and row["phi_diffusive"] == pytest.approx(2.0)
    assert row["phi_diffusive_max"] == pytest.approx(2.0)
    assert row["tt_over_rr_caged"] == pytest.approx(0.6)
    # the diffusive bins' tensor (D_tt/D_rr 3, D_rt/D_rr +0.1) against the paper's: at ratio 2 its phi_min would be
    # 0.5 atan2(-0.2, -1) + 90 = -5.65 deg; 25 deg at ratio 3 needs D_rt/D_rr = -tan(50 deg) = -1.19
    assert row["tt_over_rr_diffusive"] == pytest.approx(3.0)
    assert row["phi_at_paper_ratio"] == pytest.approx(-np.degrees(np.arctan(0.2)) / 2, abs=1e-9)
    assert row["rt_for_paper_phi"] == pytest.approx(-np.tan(np.deg2rad(50.0)), rel=1e-9)


def test_pooling_by_setting_and_the_cli_guard(tmp_path):
    from pathlib import Path

    assert pc.setting_of(Path("out/band_area_fraction_0.85-s777")) == "band_area_fraction_0.85"
    rows = pd.DataFrame(dict(setting=["a", "a", "b"], run=["a-s1", "a-s2", "b-s1"], phi_all=[1.0, 3.0, 5.0]))
    t = pc.pooled(rows).set_index("setting")
    assert t.loc["a", "phi_all"] == 2.0 and t.loc["a", "phi_all_err"] == pytest.approx(1.0)
    assert t.loc["a", "n_seeds"] == 2 and np.isnan(t.loc["b", "phi_all_err"])
    with pytest.raises(SystemExit, match="alpha-min"):
        pc.main([str(tmp_path), "--alpha-min", "1.5"])
    with pytest.raises(SystemExit, match="analysis/diffusivity.csv"):
        pc.main([str(tmp_path)])
