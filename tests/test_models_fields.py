"""Fields from the paper's fits and from measured tables (postproc.models.fields)."""
import numpy as np
import pandas as pd
import pytest

from postproc.models.diffusivity_tables import read_diffusivity_csv
from postproc.models.fields import paper_walk_fields, uniform_shear_fields
from postproc.models.velocity_profiles import read_profile_csv


def test_paper_defaults():
    f = paper_walk_fields()
    r = np.array([0.0, 2.0, 5.0])
    np.testing.assert_allclose(f.v(r), 0.28 * 1.071 * np.exp(-0.521 * r))
    np.testing.assert_allclose(f.shear_rate(r), 0.521 * f.v(r))
    # tau = 1 s: D = c^2 gamma_dot / 2 -> 0.115 and 0.218 gamma_dot (paper Fig. 9: 0.108, 0.223); ratio 1.9
    np.testing.assert_allclose(f.D_rr(r) / f.shear_rate(r), 0.48**2 / 2)
    np.testing.assert_allclose(f.D_tt(r) / f.D_rr(r), (0.66 / 0.48) ** 2)
    v, Lr, Lt = f.step_fields(r, 0.25)  # fused fast path equals the separate callables
    np.testing.assert_allclose([v, Lr**2 / 0.5, Lt**2 / 0.5], [f.v(r), f.D_rr(r), f.D_tt(r)], rtol=1e-13)
    # tau = 1 s, dt = tau: the paper's step lengths L = c gamma_dot^(1/2)
    _, Lr, Lt = f.step_fields(r, 1.0)
    np.testing.assert_allclose([Lr, Lt], [0.48 * np.sqrt(f.shear_rate(r)), 0.66 * np.sqrt(f.shear_rate(r))])


def test_measured_tables_roundtrip(tmp_path):
    r_mid = np.arange(0.25, 15, 0.5)
    pd.DataFrame({"r_mid": r_mid, "v_theta": 0.3 * np.exp(-0.521 * r_mid)}).to_csv(tmp_path / "p.csv", index=False)
    v, g = read_profile_csv(tmp_path / "p.csv")
    r = np.linspace(1, 10, 19)
    np.testing.assert_allclose(v(r), 0.3 * np.exp(-0.521 * r), rtol=2e-3)
    np.testing.assert_allclose(g(r), 0.521 * 0.3 * np.exp(-0.521 * r), rtol=0.03)  # PCHIP derivative
    assert g(np.array([20.0]))[0] == 0.0
    f = paper_walk_fields("table", profile_csv=tmp_path / "p.csv")
    np.testing.assert_allclose(f.D_rr(r), 0.48**2 / 2 * g(r))
    lo = np.arange(0, 5.0)
    pd.DataFrame({"r_lo": lo, "r_hi": lo + 1, "D_rr": 0.1 * (lo + 1), "D_tt": 0.2 * (lo + 1)}).to_csv(
        tmp_path / "d.csv", index=False)
    Drr, Dtt, Drt = read_diffusivity_csv(tmp_path / "d.csv")
    np.testing.assert_allclose(Drr(np.array([0.5, 1.0, 9.0])), [0.1, 0.15, 0.5])
    assert Drt is None


def test_bad_fields():
    with pytest.raises(ValueError, match="profile must be one of"):
        paper_walk_fields("linear")
    with pytest.raises(ValueError, match="D_xy"):
        uniform_shear_fields(0.1, 0.01, 0.02, 0.01)
    with pytest.raises(ValueError, match="tau"):
        paper_walk_fields(tau=0)
