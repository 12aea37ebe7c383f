"""postproc.stress: the contact stress of synthetic contacts with a known tensor, and its principal angle."""
import numpy as np
import pandas as pd
import pytest

from postproc import stress as S

R_I = 30.0


def _contacts(n_blocks=4, per_bin=400, phi0=0.0, fn=2.0, ft=0.0, dist=1.0, seed=0):
    """Contacts in bins 0-1, 1-2, 2-3 d: normal at phi0 (deg from r-hat toward theta-hat), normal force fn along it
    and tangential force ft along the normal rotated +90 deg."""
    rng = np.random.default_rng(seed)
    n = n_blocks * per_bin * 3
    p = np.deg2rad(phi0)
    n_r, n_t = np.cos(p), np.sin(p)
    return pd.DataFrame(dict(block=np.repeat(np.arange(n_blocks), per_bin * 3),
                             r=np.tile(np.repeat([0.5, 1.5, 2.5], per_bin), n_blocks) + rng.uniform(-0.4, 0.4, n),
                             n_r=n_r, n_t=n_t, dist=dist, f_r=fn * n_r - ft * n_t, f_t=fn * n_t + ft * n_r))


def test_normal_forces_along_a_known_angle_give_that_tensor_and_angle():
    tab = _contacts(phi0=25.0)
    sp = S.stress_profile(tab, R_I, [0.0, 1.0, 2.0, 3.0])
    area = np.pi * ((R_I + sp["r_hi"]) ** 2 - (R_I + sp["r_lo"]) ** 2)
    s = 400 * 2.0 * 1.0 / area  # contacts per bin per block x fn x dist / area
    c, si = np.cos(np.deg2rad(25.0)), np.sin(np.deg2rad(25.0))
    np.testing.assert_allclose(sp["sigma_rr"], s * c * c)
    np.testing.assert_allclose(sp["sigma_tt"], s * si * si)
    np.testing.assert_allclose(sp["sigma_rt"], s * c * si)
    np.testing.assert_allclose(sp["psi_deg"], 25.0)
    np.testing.assert_allclose(sp["asym"], 0.0, atol=1e-15)
    np.testing.assert_allclose(sp["pressure"], s / 2)
    assert (sp["n_contacts"] == 400).all() and list(sp.columns) == S.STRESS_COLUMNS
    np.testing.assert_allclose(sp["sigma_rr_se"], 0.0, atol=1e-12)  # every block alike


def test_a_tangential_force_adds_shear_and_an_antisymmetric_part():
    sp = S.stress_profile(_contacts(phi0=0.0, fn=2.0, ft=0.5), R_I, [0.0, 1.0, 2.0, 3.0])
    area = np.pi * ((R_I + sp["r_hi"]) ** 2 - (R_I + sp["r_lo"]) ** 2)
    np.testing.assert_allclose(sp["sigma_rt"], 400 * 0.5 / 2 / area)  # (f_r l_t + f_t l_r)/2 = ft dist / 2
    np.testing.assert_allclose(sp["asym"], -400 * 0.5 / 2 / area)
    np.testing.assert_allclose(sp["mu_eff"], 0.5 / 2 / 2.0)
    assert (sp["psi_deg"] > 0).all()


def test_a_block_without_contacts_in_a_bin_counts_as_zero_and_the_error_sees_it():
    tab = _contacts(n_blocks=4)
    tab = tab[~((tab["block"] == 3) & (tab["r"] < 1.0))]
    sp = S.stress_profile(tab, R_I, [0.0, 1.0, 2.0, 3.0])
    full = S.stress_profile(_contacts(n_blocks=4), R_I, [0.0, 1.0, 2.0, 3.0])
    assert sp["sigma_rr"][0] == pytest.approx(0.75 * full["sigma_rr"][0])
    assert sp["sigma_rr_se"][0] > 0 and sp["sigma_rr"][1] == pytest.approx(full["sigma_rr"][1])


def test_the_hoop_ratio_that_puts_the_compressive_axis_at_an_angle():
    for mu in (0.1, 0.19, 0.4):
        for psi in (10.0, 25.0, 40.0, 50.0, 80.0):
            q = S.hoop_ratio_for_angle(mu, psi)
            if np.isfinite(q):
                assert q > 0 and float(S.principal_angle(1.0, q, mu)) == pytest.approx(psi)
            assert (q < 1) == (psi < 45) if np.isfinite(q) else True
    assert float(S.principal_angle(1.0, 1.0, 0.2)) == pytest.approx(45.0)  # equal normal stresses: 45 deg
    assert np.isnan(S.hoop_ratio_for_angle(0.4, 10.0))  # would need a tensile hoop stress (-1.2)
    assert np.isnan(S.hoop_ratio_for_angle(-0.2, 25.0)) and np.isnan(S.hoop_ratio_for_angle(0.2, 95.0))
    assert float(S.principal_angle(1.0, 2.0, -0.0)) == pytest.approx(90.0)  # in (-90, 90]


@pytest.mark.lammps
def test_the_chain_angle_benchmark_on_a_real_run_with_tangential_forces(tiny_run):
    """benchmarks/stress_chain_angle.py on the tiny run: its dump holds the tangential forces, which carry part of
    sigma_rt (0 < share < 1), and the pooled psi is the principal angle of the pooled stress."""
    from benchmark_scripts import load

    sca = load("stress_chain_angle")
    prof, row = sca.run_rows(tiny_run)
    assert row["tangential"] and 0.0 < row["tangential_share"] < 1.0
    assert row["psi_deg"] == pytest.approx(float(S.principal_angle(row["sigma_rr"], row["sigma_tt"], row["sigma_rt"])))
    assert row["sigma_rr"] > 0 and row["sigma_tt"] > 0 and row["sigma_rt"] > 0  # compressive, sheared with the wheel
    assert -90.0 < row["fabric_deg"] <= 90.0 and list(prof.columns) == S.STRESS_COLUMNS + ["run"]
    assert 0.7 < row["torque_ratio"] < 1.1  # the stress next to the wheel carries its torque (less the base friction)
    text = sca.markdown(pd.DataFrame([row]), prof)
    assert "| yes |" in text and text.count("\n| ") >= 3
