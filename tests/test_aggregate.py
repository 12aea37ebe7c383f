"""postproc.aggregate: D = k γ̇ per run and pooled, with errors from each run's joint bootstrap resamples."""
import numpy as np
import pandas as pd
import pytest

from postproc.aggregate import collect_samples, rate_independence, shear_scaling
from postproc.bootstrap import samples_table


def _run_rows(run, scale, n_bins=6):
    r = np.arange(n_bins, dtype=float)
    d = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, shear_rate=scale * 0.2 * np.exp(-0.5 * r)))
    for c, k in (("rr", 0.1), ("tt", 0.3), ("rt", -0.02)):
        d[f"D_{c}"] = k * d["shear_rate"]  # D = k γ̇ exactly: the residuals see no error
    return d.assign(run=run, wheel_speed_sim=scale, paper_frequency_mhz=scale, seed=1, frame_dt_s=1.0)


def test_each_runs_error_and_the_pooled_one_come_from_the_resamples_written_beside_its_table(tmp_path):
    rng = np.random.default_rng(5)
    rows, sds = [], (0.04, 0.08)
    for i, sd in enumerate(sds):
        run = tmp_path / f"run{i}"
        (run / "analysis").mkdir(parents=True)
        d = _run_rows(str(run), 1.0 + i)
        f = 1.0 + sd * rng.standard_normal((400, 1, 1))  # one common factor per resample
        samples_table(d, f * d[["D_rr", "D_tt", "D_rt"]].to_numpy()[None]).to_csv(run / "analysis" / "diffusivity_boot.csv", index=False)
        rows.append(d)
    rows.append(_run_rows(str(tmp_path / "old"), 1.5))  # analysed before the resamples were written
    rows = pd.concat(rows, ignore_index=True)
    samples = collect_samples(rows)
    assert samples[str(tmp_path / "old")] is None and samples[str(tmp_path / "run0")].shape == (400, 6, 3)
    table = shear_scaling(rows, samples=samples).set_index(["run", "component"])
    for i, sd in enumerate(sds):
        assert table.loc[(str(tmp_path / f"run{i}"), "tt"), "k_err"] == pytest.approx(0.3 * sd, rel=0.1)
    assert table.loc[(str(tmp_path / "old"), "tt"), "k_err"] < 1e-12  # the residuals' error: none
    assert table.loc[("all", "tt"), "k_err"] < 1e-12  # one run without resamples: no stack
    both = rows[rows.run != str(tmp_path / "old")]
    pooled = shear_scaling(both, samples=samples).set_index(["run", "component"]).loc[("all", "tt")]
    A = [(_run_rows("x", s)["shear_rate"][2:] ** 2).sum() for s in (1.0, 2.0)]  # bins r >= 2 d
    want = 0.3 * np.hypot(A[0] * sds[0], A[1] * sds[1]) / sum(A)
    assert pooled["k"] == pytest.approx(0.3) and pooled["k_err"] == pytest.approx(want, rel=0.1)
    check = rate_independence(shear_scaling(both, samples=samples)).set_index("component")
    assert check.loc["tt", "n_runs"] == 2 and check.loc["tt", "consistent"]  # same k, finite errors


def test_resamples_that_do_not_match_the_rows_are_refused():
    rows = _run_rows("a", 1.0)
    with pytest.raises(ValueError, match="resamples hold 5 bins, its rows 6"):
        shear_scaling(rows, samples={"a": np.ones((200, 5, 3))})
