"""`couette model walk|moments` (postproc.models.cli) and the c1, c2 fit (postproc.models.calibrate)."""
import argparse

import numpy as np
import pandas as pd
import pytest

from postproc.models import cli
from postproc.models.calibrate import fit_step_constants, model_diffusivity
from postproc.models.fields import paper_walk_fields
from postproc.models.random_walk import random_walk

MSD_REQUIRED = ["r_lo", "r_hi", "n", "lag", "t", "msd_rr", "msd_tt", "msd_rt", "flow_removal"]
DIFF_REQUIRED = ["r_lo", "r_hi", "n", "shear_rate", "D_rr", "D_tt", "D_rt",
                 "D_rr_lo", "D_rr_hi", "D_tt_lo", "D_tt_hi", "D_rt_lo", "D_rt_hi"]


def _parser():
    p = argparse.ArgumentParser(prog="couette")
    cli.add_parser(p.add_subparsers(dest="command", required=True))
    return p


def _run(argv):
    args = _parser().parse_args(argv)
    return args.func(args)


def test_walk_and_moments_write_analyze_tables(tmp_path):
    for cmd, extra in (("walk", ["--walkers", "20000", "--substeps", "4"]), ("moments", ["--h", "0.1"])):
        out = tmp_path / cmd
        assert _run(["model", cmd, "--t-max", "30", "--r0-max", "4", "--out", str(out)] + extra) == 0
        msd, diff = pd.read_csv(out / "msd.csv"), pd.read_csv(out / "diffusivity.csv")
        assert set(MSD_REQUIRED) <= set(msd.columns) and set(DIFF_REQUIRED) <= set(diff.columns)
        assert set(msd.flow_removal) == {"current", "initial", "none"}
        assert msd.lag.max() == 30 and np.allclose(msd.t, msd.lag)
        assert list(diff.r_lo) == [0.0, 1.0, 2.0, 3.0]
    w, m = (pd.read_csv(tmp_path / c / "diffusivity.csv") for c in ("walk", "moments"))
    # the two models agree on D(r) (5-30 s slopes) within 5 % (MC error ~1 %, walk dt bias < 1 %)
    np.testing.assert_allclose(w.D_rr, m.D_rr, rtol=0.05)
    np.testing.assert_allclose(w.D_tt, m.D_tt, rtol=0.05)


@pytest.mark.parametrize("argv, field", [
    (["model", "walk", "--t-max", "2.5"], "--t-max"),
    (["model", "walk", "--walkers", "1"], "--walkers"),
    (["model", "moments", "--h", "0.3"], "h="),
    (["model", "moments", "--c1", "-1"], "c1"),
])
def test_bad_input_names_the_field(argv, field, tmp_path):
    with pytest.raises(ValueError, match=field):
        _run(argv + ["--out", str(tmp_path)])


def test_fit_recovers_paper_constants_from_walk_D(tmp_path):
    """D(r) measured on the paper's walk (c1 = 0.48, c2 = 0.66) -> fitted c1, c2 within 2 %."""
    f = paper_walk_fields()
    msd = random_walk(f, n_walkers=80_000, n_steps=30, substeps=4, r0_range=(0, 8), bin_width=1, seed=3)
    D = model_diffusivity(msd, f)
    D.to_csv(tmp_path / "D.csv", index=False)
    res = fit_step_constants(D, r_min=1.0)
    assert res["c1"] == pytest.approx(0.48, rel=0.02) and res["c2"] == pytest.approx(0.66, rel=0.02)
    assert res["ratio"] == pytest.approx(1.9, rel=0.05)
    # a 20 % wrong starting guess converges to the same place; the CLI path writes the fit
    assert fit_step_constants(D, r_min=1.0, guess=(0.4, 0.8))["c1"] == pytest.approx(res["c1"], rel=1e-3)
    assert _run(["model", "moments", "--t-max", "30", "--r0-max", "3", "--fit-to", str(tmp_path / "D.csv"),
                 "--fit-r-min", "1", "--out", str(tmp_path / "fit")]) == 0
    import json
    info = json.loads((tmp_path / "fit" / "model.json").read_text())
    assert info["fit"]["c1"] == pytest.approx(res["c1"], rel=1e-3)
