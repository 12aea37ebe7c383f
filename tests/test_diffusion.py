"""D tensors from MSD slopes: known anisotropic tensors, bootstrap CIs, msd.csv-only path, shear scaling."""
import numpy as np
import pandas as pd
import pytest

from postproc import diffusion as pd_
from postproc import msd as pm
from postproc import profile as pp
from postproc import synthetic
from postproc.shear_scaling import fit_shear_scaling

D_TRUE = synthetic.tensor_from_axes(0.05, 0.15, 25.0)  # minimum 0.05 d^2/s at phi = 25 deg


@pytest.fixture(scope="module")
def aniso():
    tr = synthetic.random_walk(n_grains=2000, n_frames=400, frame_dt=0.5, D=D_TRUE, r_range=(20.0, 21.0),
                               wheel_radius=40.0, v_profile=lambda r: 0.01 * (r + 40.0), seed=11)  # solid body
    edges = np.array([0.0, 60.0])  # one bin holding every grain
    prof = pp.velocity_profile(tr, edges=edges)
    res = pm.compute_msd(tr, edges=edges, profile=prof, keep_lag=61)
    return tr, res, prof


def test_anisotropic_tensor_within_5_percent(aniso):
    tr, res, prof = aniso
    tab = pd_.diffusivity_table(res, (5.0, 30.0), prof, n_boot=200, seed=1)
    row = tab.iloc[0]
    dmax = 0.15
    assert row["D_rr"] == pytest.approx(D_TRUE[0, 0], rel=0.05)
    assert row["D_tt"] == pytest.approx(D_TRUE[1, 1], rel=0.05)
    assert abs(row["D_rt"] - D_TRUE[0, 1]) < 0.05 * dmax
    assert row["D_rt"] < 0  # principal axis rotated toward +phi
    for c, true in (("rr", D_TRUE[0, 0]), ("tt", D_TRUE[1, 1]), ("rt", D_TRUE[0, 1])):
        lo, hi = row[f"D_{c}_lo"], row[f"D_{c}_hi"]
        assert lo < row[f"D_{c}"] < hi and 0 < hi - lo < 0.1 * dmax
        # truth within the 95% interval widened by half its width (one seed; ~1% chance to miss)
        assert lo - 0.5 * (hi - lo) < true < hi + 0.5 * (hi - lo)
    assert row["alpha_rr"] == pytest.approx(1.0, abs=0.05) and row["alpha_tt"] == pytest.approx(1.0, abs=0.05)


def test_table_only_path_matches_bootstrap_point_values(aniso):
    tr, res, prof = aniso
    full = pd_.diffusivity_table(res, (5.0, 30.0), prof, n_boot=0)
    from_csv = pd_.diffusivity_from_msd(res.table(), fit_window=(5.0, 30.0))
    for c in ("D_rr", "D_tt", "D_rt"):
        np.testing.assert_allclose(from_csv[c], full[c], rtol=1e-12)
    assert from_csv[["D_rr_lo", "D_tt_hi"]].isna().all().all()
    assert list(from_csv.columns[:13]) == pd_.DIFF_COLUMNS


def test_slope_is_half_msd_slope_on_exact_lines():
    t = np.arange(0, 40.5, 0.5)
    rows = []
    for lo, (a, b, c) in {0.0: (0.2, 0.4, -0.06), 1.0: (0.02, 0.05, 0.0)}.items():
        for k, tt in enumerate(t):
            rows.append(dict(r_lo=lo, r_hi=lo + 1, n=10, lag=k, t=tt, msd_rr=a * tt + 0.3, msd_tt=b * tt,
                             msd_rt=c * tt, flow_removal="current"))
    out = pd_.diffusivity_from_msd(pd.DataFrame(rows))
    np.testing.assert_allclose(out["D_rr"], [0.1, 0.01], rtol=1e-12)
    np.testing.assert_allclose(out["D_tt"], [0.2, 0.025], rtol=1e-12)
    np.testing.assert_allclose(out["D_rt"], [-0.03, 0.0], atol=1e-14)
    # window restricted to 5-30 s: a kink outside it is ignored
    rows2 = [dict(r, msd_rr=r["msd_rr"] + (100 * (r["t"] - 30) if r["t"] > 30 else 0)) for r in rows]
    np.testing.assert_allclose(pd_.diffusivity_from_msd(pd.DataFrame(rows2))["D_rr"], [0.1, 0.01], rtol=1e-12)


def test_sparse_bins_nan_with_n_never_inf():
    rng = np.random.default_rng(0)
    tr = synthetic.random_walk(n_grains=40, n_frames=120, D=[[0.02, 0], [0, 0.04]], r_range=(3.0, 4.0), seed=2)
    # add one lone grain far away
    from postproc.tracks import Tracks

    r = np.column_stack([tr.r, np.full(120, 12.5)])
    th = np.column_stack([tr.theta, rng.normal(0, 0.001, 120).cumsum()])
    tr2 = Tracks(r=r, theta=th, wheel_radius=tr.wheel_radius, frame_dt=tr.frame_dt, ids=np.arange(41), diameter=np.ones(41))
    tab = pd_.diffusivity_bootstrap(tr2, n_boot=30)
    lone = tab[tab["r_lo"] == 12.0].iloc[0]
    assert lone["n"] == 1 and np.isnan(lone["D_rr"]) and np.isnan(lone["D_rr_lo"])
    empty = tab[tab["n"] == 0]
    assert len(empty) > 0 and empty[["D_rr", "D_tt", "D_rt"]].isna().all().all()
    assert not np.isinf(tab.select_dtypes(float).to_numpy()).any()


def test_shear_scaling_through_origin():
    g = np.array([0.01, 0.05, 0.1, 0.5, 1.0])
    diff = pd.DataFrame(dict(r_lo=[1, 2, 3, 4, 5.0], D_rr=0.108 * g, D_tt=0.223 * g, D_rt=-0.01 * g, shear_rate=g))
    fits = fit_shear_scaling(diff, r_min=2.0).set_index("component")
    assert fits.loc["tt", "k"] == pytest.approx(0.223) and fits.loc["rr", "k"] == pytest.approx(0.108)
    assert fits.loc["rr", "n_bins"] == 4 and fits.loc["tt", "k_err"] == pytest.approx(0.0, abs=1e-12)
    assert fits.loc["tt", "ratio_median"] == pytest.approx(0.223)


def test_fit_window_checked():
    with pytest.raises(ValueError, match="fit_window"):
        pd_.diffusivity_from_msd(pd.DataFrame(dict(r_lo=[0], r_hi=[1], t=[0], msd_rr=[0], msd_tt=[0], msd_rt=[0])),
                                 fit_window=(30, 5))


def test_zero_shear_bins_give_nan_D_per_shear_with_a_reason():
    from postproc.diffusion import add_shear_ratios

    tab = pd.DataFrame({"r_lo": [0.0, 1.0, 2.0, 3.0, 4.0], "shear_rate": [0.2, 0.05, 1e-6, 0.0, np.nan],
                        "D_rr": [0.02, 0.005, 1e-4, 1e-4, 1e-4], "D_tt": [0.04, 0.01, 2e-4, 2e-4, 2e-4]})
    out = add_shear_ratios(tab)
    np.testing.assert_allclose(out.D_rr_per_shear[:2], [0.1, 0.1])
    np.testing.assert_allclose(out.D_tt_per_shear[:2], [0.2, 0.2])
    assert out.D_rr_per_shear[2:].isna().all() and np.isfinite(out.D_tt_per_shear[:2]).all()
    assert not np.isinf(out[["D_rr_per_shear", "D_tt_per_shear"]].to_numpy()).any()
    assert list(out.shear_note[:2]) == ["", ""]
    assert "zero shear" in out.shear_note[2] and "<= 0" in out.shear_note[3] and "no shear rate" in out.shear_note[4]
