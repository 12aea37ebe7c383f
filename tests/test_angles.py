"""D_phiphi(phi) and phi_min: projection identity, known rotated tensors, wrap at +-90, CIs."""
import numpy as np
import pytest

from postproc import angles as pa
from postproc import diffusion as pdiff
from postproc import msd as pm
from postproc import profile as pp
from postproc import synthetic


@pytest.mark.parametrize("phi0", [-85.0, -40.0, 0.0, 12.5, 25.0, 60.0, 89.0, 90.0])
def test_phi_min_exact_and_parabola_on_known_tensors(phi0):
    D = synthetic.tensor_from_axes(0.05, 0.2, phi0)
    ex = pa.phi_min_exact(D[0, 0], D[1, 1], D[0, 1])
    par = pa.phi_min_parabola(pa.PHI_GRID, pa.d_phiphi(D[0, 0], D[1, 1], D[0, 1], pa.PHI_GRID))
    d = lambda a, b: abs(pa.wrap180(a - b))
    assert d(ex, phi0) < 1e-9
    assert d(par, phi0) < 0.5  # a parabola on a sinusoid, +-30 deg: small bias
    dphi = pa.d_phiphi(D[0, 0], D[1, 1], D[0, 1], [phi0, phi0 + 90])
    np.testing.assert_allclose(dphi, [0.05, 0.2], rtol=1e-12)


def test_sign_convention_negative_D_rt_gives_positive_phi_min():
    assert pa.phi_min_exact(0.1, 0.2, -0.02) > 0
    assert pa.phi_min_exact(0.1, 0.2, +0.02) < 0
    assert pa.phi_min_exact(0.1, 0.2, 0.0) == 0.0
    assert np.isnan(pa.phi_min_exact(np.nan, 0.2, 0.0))
    assert np.isnan(pa.phi_min_parabola(pa.PHI_GRID, np.full(pa.PHI_GRID.size, np.nan)))


def test_projection_of_steps_equals_tensor_formula():
    """The paper's procedure: project each step on the phi axis, MSD slope -> equals the tensor projection."""
    D = synthetic.tensor_from_axes(0.05, 0.15, 30.0)
    tr = synthetic.random_walk(n_grains=80, n_frames=120, D=D, r_range=(3.0, 5.0), seed=2,
                               v_profile=lambda r: 0.3 * np.exp(-0.4 * r))
    edges = pp.bin_edges(tr.r, 1.0)
    prof = pp.velocity_profile(tr, edges=edges)
    res = pm.compute_msd(tr, edges=edges, profile=prof)
    diff = pdiff.diffusivity_table(res, (5.0, 30.0), prof, n_boot=0, min_grains=1)
    pc = pm.polar_coordinates(tr, prof, "current")
    bins = pp.digitize(tr.r, edges)
    lags = np.arange(10, 61)
    for phi in (-60.0, 20.0, 75.0):
        p = np.deg2rad(phi)
        x = np.cos(p) * pc["r"] + np.sin(p) * pc["s"]
        for b in np.unique(bins):
            msd = [np.mean(((x[k:] - x[:-k]) ** 2)[bins[:-k] == b]) if (bins[:-k] == b).any() else np.nan for k in lags]
            direct = 0.5 * pdiff.masked_slope(lags * tr.frame_dt, np.array(msd))
            tensor = pa.d_phiphi(diff["D_rr"].iloc[b], diff["D_tt"].iloc[b], diff["D_rt"].iloc[b], [phi])[0]
            if np.isfinite(direct):
                assert tensor == pytest.approx(direct, rel=1e-8, abs=1e-12)


def test_tables_from_synthetic_anisotropy_within_3_degrees():
    D = synthetic.tensor_from_axes(0.05, 0.15, 25.0)
    tr = synthetic.random_walk(n_grains=2000, n_frames=300, D=D, r_range=(20.0, 21.0), wheel_radius=40.0, seed=4)
    edges = np.array([0.0, 60.0])
    res = pm.compute_msd(tr, edges=edges, flow_removal="none", keep_lag=61)
    samples = pdiff.bootstrap_tensors(res, (5.0, 30.0), n_boot=100)
    diff = pdiff.diffusivity_table(res, (5.0, 30.0), samples=samples)
    ang = pa.angles_table(diff, samples=samples)
    assert list(ang.columns[:5]) == ["r_lo", "r_hi", "n", "phi_deg", "D_phiphi"]
    assert ang["phi_deg"].min() == -90 and ang["phi_deg"].max() == 90
    row = ang.loc[ang["D_phiphi"].idxmin()]
    assert abs(row["phi_deg"] - 25) <= 5 and row["D_phiphi_lo"] < row["D_phiphi"] < row["D_phiphi_hi"]
    pm_ = pa.phi_min_table(diff, samples=samples).iloc[0]
    assert abs(pm_["phi_min_deg"] - 25.0) < 3.0 and abs(pm_["phi_min_exact_deg"] - 25.0) < 3.0
    assert pm_["phi_min_lo"] < 25.0 < pm_["phi_min_hi"]
    assert pm_["phi_min_exact_lo"] < pm_["phi_min_exact_deg"] < pm_["phi_min_exact_hi"]
    assert pm_["D_min"] == pytest.approx(0.05, rel=0.05)


def test_ci_wraps_across_90():
    rng = np.random.default_rng(0)
    D = synthetic.tensor_from_axes(0.05, 0.2, 89.0)
    samples = np.stack([D[0, 0] + 0.003 * rng.standard_normal(200), D[1, 1] + 0.003 * rng.standard_normal(200),
                        D[0, 1] + 0.003 * rng.standard_normal(200)], axis=-1)[:, None, :]
    import pandas as pd

    diff = pd.DataFrame(dict(r_lo=[0.0], r_hi=[1.0], n=[10], D_rr=[D[0, 0]], D_tt=[D[1, 1]], D_rt=[D[0, 1]]))
    row = pa.phi_min_table(diff, samples=samples).iloc[0]
    assert row["phi_min_exact_lo"] < 89.0 < row["phi_min_exact_hi"]
    assert row["phi_min_exact_hi"] - row["phi_min_exact_lo"] < 10  # not a spurious ~180 deg interval


def test_the_off_diagonal_and_the_ratio_that_put_phi_min_at_an_angle_invert_phi_min_exact():
    q = np.array([1.2, 2.0, 3.0, 4.1])
    phi = np.array([5.0, 20.0, 25.0, 30.0])
    c = pa.rt_for_phi_min(q[:, None], phi[None, :])
    np.testing.assert_allclose(pa.phi_min_exact(1.0, q[:, None], c), np.broadcast_to(phi, c.shape), atol=1e-9)
    assert c.max() < 0  # phi_min > 0 needs D_rt < 0
    np.testing.assert_allclose(pa.rt_for_phi_min(2.0, 20.0), -np.tan(np.deg2rad(40.0)) / 2)  # -0.42
    q_back = pa.ratio_for_phi_min(c, phi[None, :])
    np.testing.assert_allclose(q_back, np.broadcast_to(q[:, None], c.shape), rtol=1e-9)
    # the paper's ratio (about 2) with |D_rt| a tenth of D_rr: phi_min is at most ~5.7 deg
    assert 5.6 < float(pa.phi_min_exact(1.0, 2.0, -0.1)) < 5.8
    # no ratio turns a positive D_rt into a positive phi_min; no ratio > 1 for |phi| >= 45 deg
    assert np.isnan(pa.ratio_for_phi_min(0.05, 20.0)) and np.isnan(pa.rt_for_phi_min(2.0, 50.0))
    assert np.isnan(pa.rt_for_phi_min(0.8, 20.0))
