"""postproc.report.bin_means: a mean over r bins with its CI from joint bootstrap resamples, or from independent bins."""
import numpy as np
import pandas as pd
import pytest

from postproc import angles as pang
from postproc.bootstrap import MIN_RESAMPLES, samples_table
from postproc.report.bin_means import mean_with_ci, resampled
from postproc.tables import Z95


def _diff(n_bins=4):
    r = np.arange(n_bins, dtype=float)
    return pd.DataFrame(dict(r_lo=r, r_hi=r + 1, n=50, D_rr=0.01 * (1 + r), D_tt=0.03 * (1 + r), D_rt=-0.004 * (1 + r),
                             shear_rate=0.1 / (1 + r)))


def test_perfectly_correlated_bins_keep_the_whole_width_independent_ones_shrink_it():
    d = _diff()
    rng = np.random.default_rng(0)
    common = rng.normal(0.0, 0.002, 400)  # every bin moves together in each resample
    S = np.stack([d[c].to_numpy()[None, :] + common[:, None] * (1 + np.arange(4))[None, :]
                  for c in ("D_rr", "D_tt", "D_rt")], -1)
    boot = samples_table(d, S)
    assert len(boot) == 400 * 4 and set(boot.columns) == {"resample", "r_lo", "r_hi", "D_rr", "D_tt", "D_rt"}
    q_lo, q_hi = np.quantile(S[..., 0].mean(1), [0.025, 0.975])
    d["D_rr_lo"], d["D_rr_hi"] = np.quantile(S[..., 0], [0.025, 0.975], axis=0)
    sel = np.ones(4, bool)
    m, lo, hi = mean_with_ci(d, "D_rr", sel, resampled(boot, d, "D_rr"))
    assert m == pytest.approx(d["D_rr"].mean()) and (lo, hi) == pytest.approx((q_lo, q_hi))
    m2, lo2, hi2 = mean_with_ci(d, "D_rr", sel)  # independent: sqrt(sum se^2) / k
    se = (d["D_rr_hi"] - d["D_rr_lo"]) / (2 * Z95)
    assert hi2 - m2 == pytest.approx(Z95 * np.sqrt((se ** 2).sum()) / 4)
    assert (hi - lo) > 1.7 * (hi2 - lo2)  # 4 perfectly correlated bins: about 2x (sqrt 4)


def test_shear_ratio_phi_min_and_fallbacks():
    d = _diff()
    rng = np.random.default_rng(1)
    S = np.stack([d[c].to_numpy()[None, :] * (1 + 0.05 * rng.standard_normal((300, 4))) for c in ("D_rr", "D_tt", "D_rt")], -1)
    boot = samples_table(d, S)
    k = resampled(boot, d, "D_tt/shear")
    np.testing.assert_allclose(k.to_numpy(), (S[..., 1] / d["shear_rate"].to_numpy()[None, :]).T)
    phi = resampled(boot, d, "phi_min")
    own = pang.phi_min_parabola(pang.PHI_GRID, pang.d_phiphi(d["D_rr"], d["D_tt"], d["D_rt"], pang.PHI_GRID), 30.0)
    assert (np.abs(phi.to_numpy() - own[:, None]) <= 90).all()  # unwrapped around the point estimate
    assert np.abs(np.median(phi.to_numpy(), 1) - own).max() < 5
    with pytest.raises(ValueError, match="quantity"):
        resampled(boot, d, "D_xx")
    assert resampled(None, d, "D_rr") is None
    d["D_rr_lo"], d["D_rr_hi"] = d["D_rr"] * 0.9, d["D_rr"] * 1.1
    few = boot[boot["resample"] < MIN_RESAMPLES - 1]  # too few joint resamples: the independent CI
    sel = np.ones(4, bool)
    assert mean_with_ci(d, "D_rr", sel, resampled(few, d, "D_rr")) == pytest.approx(mean_with_ci(d, "D_rr", sel))
    d.loc[1, "D_rr"] = np.nan  # an undefined bin is left out of the mean
    assert mean_with_ci(d, "D_rr", sel)[0] == pytest.approx(d["D_rr"].mean())
    assert np.isnan(mean_with_ci(d, "D_rr", np.zeros(4, bool))[0])


def test_a_slope_whose_bins_err_together_takes_its_error_from_the_joint_resamples():
    """D = k g exactly in the point estimate, every resample off by one common factor: the residuals are zero, so
    their standard error says k is exact; the joint resamples give the factor's spread (k x 0.05)."""
    from postproc.bootstrap import samples_from_table
    from postproc.report.bin_means import slope_ratio_ci
    from postproc.shear_scaling import fit_shear_scaling, resampled_slopes

    d = _diff(6)
    d["shear_rate"] = 0.2 * np.exp(-0.5 * d["r_lo"])
    for c, k in (("rr", 0.1), ("tt", 0.3), ("rt", -0.02)):
        d[f"D_{c}"] = k * d["shear_rate"]
    f = np.random.default_rng(2).normal(1.0, 0.05, (300, 1, 1))
    S = f * d[["D_rr", "D_tt", "D_rt"]].to_numpy()[None]
    S[:, 0, :] = np.nan  # a bin below r_min: left out of the fit, not a reason to drop the resample
    boot = samples_table(d, S)
    np.testing.assert_array_equal(samples_from_table(boot, d), S)
    np.testing.assert_array_equal(samples_from_table(boot, d.iloc[::-1])[:, ::-1], S)  # aligned by r_lo
    plain = fit_shear_scaling(d).set_index("component")
    joint = fit_shear_scaling(d, samples=S).set_index("component")
    assert plain.loc["tt", "k"] == pytest.approx(0.3) and plain.loc["tt", "k_err"] < 1e-12
    assert joint.loc["tt", "k"] == pytest.approx(0.3)
    assert joint.loc["tt", "k_err"] == pytest.approx(0.3 * np.std(f, ddof=1), rel=1e-9)
    K = resampled_slopes(d, S)
    assert K.shape == (300, 3) and np.allclose(K[:, 1] / K[:, 0], 3.0)
    lo, hi = slope_ratio_ci(d, samples_from_table(boot, d))  # the common factor cancels in the ratio
    assert lo == pytest.approx(3.0) and hi == pytest.approx(3.0)
    assert slope_ratio_ci(d, None) is None
    few = fit_shear_scaling(d, samples=S[:10]).set_index("component")  # too few resamples: the residuals'
    assert few.loc["tt", "k_err"] < 1e-12
    assert (joint.loc["tt", "k_err_from"], few.loc["tt", "k_err_from"]) == ("resamples", "residuals")


def test_pooled_runs_stack_their_resamples_so_the_pooled_slope_keeps_each_runs_common_factor():
    """Two runs, D = k g exactly, each run's resamples off by its own common factor (independent between runs):
    the pooled slope's SE is sqrt(A1^2 var1 + A2^2 var2) / (A1 + A2) with A = sum g^2 per run; residuals say 0."""
    from types import SimpleNamespace

    from postproc.bootstrap import stack_samples
    from postproc.report.bin_means import pooled, slope_ratio_ci
    from postproc.shear_scaling import fit_shear_scaling

    rng = np.random.default_rng(3)
    runs, A, var = [], [], []
    for n_boot, scale, sd in ((300, 1.0, 0.05), (250, 2.0, 0.10)):
        d = _diff(6)
        d["shear_rate"] = scale * 0.2 * np.exp(-0.5 * d["r_lo"])
        for c, k in (("rr", 0.1), ("tt", 0.3), ("rt", -0.02)):
            d[f"D_{c}"] = k * d["shear_rate"]
        f = rng.normal(1.0, sd, (n_boot, 1, 1))
        runs.append(SimpleNamespace(diff=d, boot=samples_table(d, f * d[["D_rr", "D_tt", "D_rt"]].to_numpy()[None])))
        A.append((d["shear_rate"][d["r_lo"] >= 2] ** 2).sum())
        var.append(np.var(f[:250], ddof=1))
    rows, S = pooled(runs)
    assert len(rows) == 12 and S.shape == (250, 12, 3)  # cut to the fewest resamples
    fit = fit_shear_scaling(rows, samples=S).set_index("component")
    want = 0.3 * np.sqrt(A[0] ** 2 * var[0] + A[1] ** 2 * var[1]) / (A[0] + A[1])
    assert fit.loc["tt", "k"] == pytest.approx(0.3) and fit.loc["tt", "k_err"] == pytest.approx(want, rel=0.05)
    assert fit_shear_scaling(rows).loc[1, "k_err"] < 1e-12  # the residuals see no error at all
    assert slope_ratio_ci(rows, S) == pytest.approx((3.0, 3.0))
    runs[1].boot = None  # a run without resamples: no stack, the residuals' error
    assert pooled(runs)[1] is None and stack_samples([]) is None


def test_runs_drawn_with_the_same_multiplicities_are_stacked_in_independent_orders():
    """Analyses share one bootstrap seed, so two runs with as many units resample alike: stacked as drawn, their
    errors would move together; the stack pairs them in a random order, so the two runs' slopes are uncorrelated."""
    from postproc.bootstrap import stack_samples

    S = np.random.default_rng(4).normal(1.0, 0.1, (400, 3, 3))
    st = stack_samples([S, S.copy()])
    assert st.shape == (400, 6, 3)
    np.testing.assert_array_equal(st[:, :3], S)  # the first run as drawn
    assert sorted(st[:, 3, 0]) == sorted(S[:, 0, 0])  # the second: the same resamples, reordered
    assert abs(np.corrcoef(st[:, 0, 0], st[:, 3, 0])[0, 1]) < 0.15  # 400 pairs: |r| < 3 sigma
