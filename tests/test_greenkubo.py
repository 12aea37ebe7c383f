"""Green-Kubo: trapezoid zero-lag weight, uncorrelated steps = MSD slope, OU velocities give sigma^2 tau."""
import numpy as np
import pytest

from postproc import diffusion as pdiff
from postproc import greenkubo as gk
from postproc import msd as pm
from postproc import profile as pp
from postproc import synthetic


def one_bin(tr):
    edges = np.array([0.0, 80.0])
    return edges, pp.velocity_profile(tr, edges=edges)


def test_zero_lag_weighs_one_half_exactly():
    tr = synthetic.random_walk(n_grains=50, n_frames=100, D=[[0.05, 0.01], [0.01, 0.1]], v_profile=lambda r: 0.2 * np.exp(-0.3 * r),
                               r_range=(2.0, 8.0), seed=3)
    edges = pp.bin_edges(tr.r, 1.0)
    prof = pp.velocity_profile(tr, edges=edges)
    vac = gk.compute_vacf(tr, edges=edges, profile=prof)
    ms = pm.compute_msd(tr, edges=edges, profile=prof).moments()
    c = vac.correlations()
    ok = vac.n > 0
    # D(K=0) = dt C(0)/2 = <dx^2>_lag1 / (2 dt): same (grain, origin) pairs, so equal to round-off
    np.testing.assert_allclose(c["D_rr_run"][ok, 0], ms["msd_rr"][ok, 1] / (2 * tr.frame_dt), rtol=1e-9)
    np.testing.assert_allclose(c["D_tt_run"][ok, 0], ms["msd_tt"][ok, 1] / (2 * tr.frame_dt), rtol=1e-9)
    np.testing.assert_allclose(c["D_rt_run"][ok, 0], ms["msd_rt"][ok, 1] / (2 * tr.frame_dt), rtol=1e-8, atol=1e-14)


def test_uncorrelated_steps_green_kubo_equals_msd_slope_not_twice():
    D = np.array([[0.04, 0.01], [0.01, 0.08]])
    tr = synthetic.random_walk(n_grains=1500, n_frames=300, D=D, r_range=(30.0, 31.0), seed=5,
                               v_profile=lambda r: 0.005 * (r + 40.0))
    edges, prof = one_bin(tr)
    vac = gk.compute_vacf(tr, edges=edges, profile=prof)
    g = gk.green_kubo_table(vac, window=(2.0, 20.0), profile=prof, n_boot=200).iloc[0]  # 50: the 2.5% point is ~1 draw
    msd = pm.compute_msd(tr, edges=edges, profile=prof)
    m = pdiff.diffusivity_table(msd, (5.0, 30.0), prof, n_boot=0).iloc[0]
    for c, i, j in (("rr", 0, 0), ("tt", 1, 1), ("rt", 0, 1)):
        assert g[f"D_{c}"] == pytest.approx(m[f"D_{c}"], abs=0.04 * D[1, 1])
        assert g[f"D_{c}"] == pytest.approx(D[i, j], abs=0.04 * D[1, 1])
    assert g["D_rr_lo"] < D[0, 0] < g["D_rr_hi"]
    assert (g["gk_t0"], g["gk_t1"]) == (2.0, 20.0)


def test_ou_velocities_give_sigma2_tau_from_both():
    tau = 2.0
    D = np.array([[0.05, 0.0], [0.0, 0.1]])  # = sigma^2 tau
    tr = synthetic.random_walk(n_grains=1500, n_frames=400, frame_dt=0.5, D=D, r_range=(30.0, 31.0), seed=8, ou_tau=tau)
    edges, prof = one_bin(tr)
    vac = gk.compute_vacf(tr, edges=edges, profile=prof, flow_removal="none")
    g = gk.green_kubo_table(vac, window=(15.0, 40.0), n_boot=0).iloc[0]
    msd = pm.compute_msd(tr, edges=edges, flow_removal="none")
    m = pdiff.diffusivity_table(msd, (10.0, 40.0), n_boot=0).iloc[0]
    for c, i in (("rr", 0), ("tt", 1)):
        assert g[f"D_{c}"] == pytest.approx(D[i, i], rel=0.06)
        assert m[f"D_{c}"] == pytest.approx(D[i, i], rel=0.06)
    c = vac.correlations()
    # correlated: C(dt) / C(0) = exp(-dt / tau)
    assert c["c_rr"][0, 1] / c["c_rr"][0, 0] == pytest.approx(np.exp(-0.5 / tau), abs=0.03)
    assert c["D_rr_run"][0, 1] > c["D_rr_run"][0, 0] * 1.5  # the integral keeps growing through the correlated time


def test_short_run_detects_window_and_sparse_bins_nan():
    tr = synthetic.random_walk(n_grains=30, n_frames=60, D=[[0.05, 0], [0, 0.1]], r_range=(2.0, 4.0), seed=1)
    tab = gk.green_kubo(tr, window=(85.0, 185.0), n_boot=20)
    t0, t1 = tab["gk_t0"].iloc[0], tab["gk_t1"].iloc[0]
    assert 0 < t0 < t1 <= 59 * tr.frame_dt and t1 - t0 <= 0.2 * 60 * tr.frame_dt + 1e-9
    assert not np.isinf(tab.select_dtypes(float).to_numpy()).any()
    sparse = tab[tab["n"] < 3]
    assert sparse[["D_rr", "D_tt", "D_rt"]].isna().all().all()
    with pytest.raises(ValueError, match="gk_window"):
        gk.plateau_window(gk.compute_vacf(tr), (10.0, 5.0))
