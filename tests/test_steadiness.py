"""The shear stage's trend test on synthetic traces with a known drift."""
import numpy as np
import pytest

from inputs.steadiness import read_trace, shear_trend, trend

REV = 10_000.0  # steps per revolution


def _trace(slope_per_rev_torque, slope_per_rev_pressure, noise=0.02, n=60, seed=0):
    rng = np.random.default_rng(seed)
    step = np.arange(1, n + 1) * (2 * REV / n)  # two revolutions
    torque = 100.0 * (1 + slope_per_rev_torque * step / REV) + 100.0 * noise * rng.standard_normal(n)
    press = 50.0 * (1 + slope_per_rev_pressure * step / REV) + 50.0 * noise * rng.standard_normal(n)
    return np.column_stack([step, torque, press])


def test_a_noisy_flat_trace_is_flat_in_most_seeds():
    flats = [trend(_trace(0.0, 0.0, seed=s), REV, tolerance=0.0)["flat"] for s in range(200)]
    # 2 sigma per quantity, two quantities: ~91% of flat traces pass with no tolerance at all
    assert 0.85 < np.mean(flats) < 0.97


def test_a_falling_pressure_is_caught_even_when_torque_is_flat():
    out = trend(_trace(0.0, -0.3, noise=0.005), REV, tolerance=0.05)
    assert not out["flat"] and out["torque"]["flat"] and not out["pressure"]["flat"]
    # the fitted change over the last half revolution: -0.3/rev * 0.5 rev * 50 = -7.5 (noise 0.25 per point)
    assert out["pressure"]["change"] == pytest.approx(-7.5, abs=1.5)
    assert out["window_revolutions"] == pytest.approx(0.5)


def test_a_small_drift_within_the_tolerance_is_flat():
    out = trend(_trace(0.02, 0.02, noise=0.001), REV, tolerance=0.05)
    assert out["torque"]["relative_change"] == pytest.approx(0.01 / 1.02, rel=0.2)
    assert out["flat"]


def test_too_few_points_is_not_flat_and_says_why(tmp_path):
    out = trend(_trace(0.0, 0.0, n=4), REV, tolerance=0.05)
    assert not out["flat"] and "trace rows" in out["reason"]
    assert "does not exist" in shear_trend(tmp_path, REV, 0.05)["reason"]


def test_a_short_shear_is_not_judged():
    trace = _trace(0.0, -3.0, noise=0.001)
    trace[:, 0] *= 0.1  # the same points over 0.2 revolutions: a window of 0.1 revolution
    out = trend(trace, REV, tolerance=0.05)
    assert out["flat"] is None and "not judged" in out["reason"]


def test_reads_a_lammps_ave_time_file(tmp_path):
    p = tmp_path / "shear_trace.dat"
    p.write_text("# Time-averaged data for fix torque_trace\n# TimeStep c_torque v_press\n10 1.5 2.5\n20 1.7 2.4\n")
    np.testing.assert_allclose(read_trace(p), [[10, 1.5, 2.5], [20, 1.7, 2.4]])


def test_the_tolerance_table_separates_the_noise_only_test_from_the_5pc_clause(tmp_path, monkeypatch):
    """benchmarks/steady_tolerance.py on a tiny run dir with a synthetic trace: a 3% fall per half revolution
    far outside its noise fails the noise-only test and passes the 5% clause."""
    from benchmark_scripts import BENCHMARKS, load

    from inputs.build import write_run_dir
    from inputs.scene import Scene, load_config

    monkeypatch.syspath_prepend(str(BENCHMARKS))
    scene = Scene(load_config("tiny"))
    write_run_dir(scene, tmp_path / "r")
    per_rev = scene.wheel_period / scene.dt
    tr = _trace(0.0, -0.06, noise=0.001)
    tr[:, 0] *= per_rev / REV
    np.savetxt(tmp_path / "r" / "shear_trace.dat", tr, header="TimeStep torque pressure")
    row = load("steady_tolerance").verdicts(tmp_path / "r", [0.0, 0.05])
    assert row["flat at 0"] is False and row["flat at 0.05"] is True
    # -0.06 per revolution x 0.5 revolution x 50, over the window's mean pressure 50 x (1 - 0.06 x 1.75); the fit's
    # error is ~0.1% of the mean at this noise
    assert float(row["pressure"].split("%")[0]) == pytest.approx(-100 * 1.5 / 44.75, abs=0.4), row["pressure"]
    assert row["reason"] == ""
    (tmp_path / "r" / "shear_trace.dat").write_text("# TimeStep torque pressure\n")  # no rows yet: said why
    empty = load("steady_tolerance").verdicts(tmp_path / "r", [0.05])
    assert empty["flat at 0.05"] is False and empty["pressure"] == "" and "empty" in empty["reason"]
