"""The Snakefile end to end on the tiny preset: decks -> LAMMPS -> analysis tables."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]


def _snakemake(workdir, *args):
    exe = Path(sys.prefix) / "bin" / "snakemake"
    cmd = [str(exe if exe.exists() else shutil.which("snakemake")), "-s", str(REPO / "Snakefile"),
           "--directory", str(workdir), "--cores", "2", *args]
    env = dict(os.environ, PATH=f"{Path(sys.prefix) / 'bin'}:{os.environ.get('PATH', '')}")
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)


def test_snakemake_tiny_end_to_end(tmp_path):
    proc = _snakemake(tmp_path, "--config", "runs=[tiny]")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    out = tmp_path / "results" / "tiny" / "analysis"
    profile = pd.read_csv(out / "profile.csv")
    msd = pd.read_csv(out / "msd.csv")
    assert {"r_lo", "r_hi", "n", "v_theta", "shear_rate"} <= set(profile.columns)
    assert {"r_lo", "r_hi", "n", "t", "msd_rr", "msd_tt", "msd_rt"} <= set(msd.columns)
    # the flow: dragged next to the wheel, falling with r over the first bins
    v = profile.sort_values("r_lo")["v_theta"].to_numpy()[:4]
    assert (v[:-1] > v[1:]).all(), v
    # MSDs grow with lag in the shear band (2 < r < 3), radial and tangential
    band = msd[(msd.r_lo == 2.0) & (msd.flow_removal == "current")].sort_values("t")
    assert band.msd_rr.iloc[-1] > band.msd_rr.iloc[1] > 0 and band.msd_tt.iloc[-1] > band.msd_tt.iloc[1] > 0
    assert "results are in" in proc.stdout + proc.stderr


def test_workflow_rejects_unknown_preset_before_running(tmp_path):
    proc = _snakemake(tmp_path, "--config", "runs=[huge]")
    assert proc.returncode != 0
    assert "huge" in proc.stdout + proc.stderr
    assert not (tmp_path / "results").exists()
