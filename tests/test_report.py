"""`couette report` on the tiny real run: every paper figure drawn, the numbers table, unavailable inputs reported."""
import argparse
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from snakemake_dry import dry_run

from postproc import report
from postproc.figures import FIGURES
from postproc.shear_scaling import fit_shear_scaling

REPO = Path(__file__).resolve().parents[1]
RUN_FILES = ("run.yaml", "scene.json", "traj.dcd", "system.data", "contacts.dump", "timing.prepare.json",
             "timing.shear.json", "timing.produce.json")


def parse(argv):
    p = argparse.ArgumentParser(prog="couette")
    sub = p.add_subparsers(dest="command", required=True)
    report.add_parser(sub)
    return p.parse_args(["report"] + argv)


def _analyzed_copy(src: Path, dst: Path) -> Path:
    """The run's files linked into dst (the session's tiny_run stays untouched) plus analysis/ from postproc.analyze."""
    from postproc import analyze
    from postproc import io as pio

    dst.mkdir(parents=True)
    for f in RUN_FILES:
        if (src / f).exists():
            os.symlink(src / f, dst / f)
    cfg = pio.load_run_config(str(dst / "run.yaml"))
    tr = pio.read_tracks(cfg["trajectory"], cfg["topology"], center=cfg["center"], wheel_radius=cfg["wheel_radius"],
                         frame_dt=cfg["frame_dt"], diameter=cfg.get("diameter", 1.0), sense=cfg.get("sense", 1),
                         types=cfg.get("flow_types"))
    analyze.analyze(tr, str(dst / "analysis"), n_boot=40)
    return dst


@pytest.fixture(scope="module")
def analyzed(tiny_run, tmp_path_factory):
    return _analyzed_copy(Path(tiny_run), tmp_path_factory.mktemp("rep") / "tiny")


@pytest.fixture(scope="module")
def built(analyzed, tmp_path_factory):
    out = tmp_path_factory.mktemp("report_out")
    args = parse([str(analyzed), "--out", str(out), "--walkers", "4000"])
    assert args.func(args) == 0
    return out


def _png_size(path):
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


def test_every_paper_figure_is_a_real_png(built):
    md = (built / "report.md").read_text()
    assert len(FIGURES) == 20 and [f.number for f in FIGURES] == list(range(1, 21))
    for spec in FIGURES:
        number, label = spec.number, spec.label
        png = built / "figures" / f"fig{number:02d}_{label.replace('-', '_')}.png"
        assert spec.png == png.name
        assert png.exists(), png
        w, h = _png_size(png)
        assert w >= 400 and h >= 250 and png.stat().st_size > 15_000, (png, w, h, png.stat().st_size)
        assert f"Fig. {number} `{label}`" in md and f"figures/{png.name}" in md
    # figures made here from the analysis tables are real, never placeholders
    section = md.split("## Missing figures", 1)[1].split("##", 1)[0]
    for label in ("VvsR", "TRdff-l2", "autocorr", "Rdff-alllayers", "DvsShearRate", "simdata", "DvsR-all",
                  "diffvsangle", "dff-crr", "dffRT-crr"):
        assert f"`{label}`" not in section, section


def test_numbers_table_has_paper_rows_with_simulated_values(built):
    num = pd.read_csv(built / "numbers.csv")
    assert list(num.columns) == report.NUMBERS_COLUMNS
    by = num.set_index("quantity")
    for q, paper in (("exponential fit decay rate", "0.521"), ("exponential fit amplitude (v/V0, r < 7.5 d)", "1.071"),
                     ("gaussian fit quadratic coefficient", "0.0534"),
                     ("D_θθ/γ̇ (one run, f = 1 mHz)", "0.200"), ("D_rr/γ̇ (one run, f = 1 mHz)", "0.108"),
                     ("D_θθ/γ̇ (all runs)", "0.223"), ("D_rr/γ̇ (all runs)", "0.108"), ("walk c1", "0.48"),
                     ("walk c2", "0.66"), ("wheel speed V_0 at f = 1 mHz", "0.28")):
        assert q in by.index, q
        assert str(by.loc[q, "paper_value"]) == paper
        assert np.isfinite(float(by.loc[q, "simulated_value"])), q
    # the tail needs resolvable bins at r >= 3 d: a value, or NaN with the reason
    tail = by.loc["v_θ tail decay rate (several frame rates)"]
    assert str(tail["paper_value"]) == "1.25"
    assert np.isfinite(float(tail["simulated_value"])) or "not measurable" in str(tail["note"])
    # CIs bracket the estimate where given
    for q in ("exponential fit decay rate", "D_θθ/γ̇ (all runs)", "D_rr/γ̇ (all runs)"):
        lo, v, hi = (float(by.loc[q, c]) for c in ("ci_lo", "simulated_value", "ci_hi"))
        assert lo <= v <= hi, (q, lo, v, hi)
    assert abs(float(by.loc["wheel speed V_0 at f = 1 mHz", "simulated_value"]) - 0.28) < 0.01
    md = (built / "report.md").read_text()
    assert "| exponential fit decay rate | 0.521 |" in md
    assert "| current (0.125 d bins) |" in md  # the runs table says through which profile the flow was removed
    for q in ("force-chain", "Green–Kubo plateau window", "φ_min next to the wheel", "vortices", "Lévy"):
        assert num["quantity"].str.contains(q, regex=False).any() or num["note"].astype(str).str.contains(q).any(), q


def test_unavailable_inputs_are_placeholders_with_the_reason(analyzed, tmp_path):
    out = tmp_path / "rep"
    args = parse([str(analyzed), "--out", str(out), "--no-walk", "--no-forces", "--dpi", "50",
                  "--figures", "stress-chains-auto", "11", "levy", "VvsR"])
    assert args.func(args) == 0
    md = (out / "report.md").read_text()
    section = md.split("## Missing figures", 1)[1].split("\n## ", 1)[0]
    assert "`stress-chains-auto`" in section and "disabled (--no-forces)" in section, section
    assert "`simdata`" in section and "disabled (--no-walk)" in section, section
    assert "`levy`" not in section and "`VvsR`" not in section
    for number, label in ((13, "stress_chains_auto"), (11, "simdata"), (19, "levy"), (2, "VvsR")):
        assert (out / "figures" / f"fig{number:02d}_{label}.png").exists()  # placeholders too: no broken links
    assert "not requested" in md
    num = pd.read_csv(out / "numbers.csv")
    chain = num[num["quantity"].str.startswith("force-chain")]
    assert len(chain) == 1 and "not measured" in chain["note"].iloc[0]


def test_importing_the_figures_sets_no_backend_or_style():
    code = ("import sys, postproc.figures, postproc.report, postproc.figures.network; "
            "print('matplotlib.pyplot' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False"


def test_several_runs_feed_the_multi_run_figures(analyzed, tmp_path):
    second = tmp_path / "results" / "rates" / "f~2"
    second.parent.mkdir(parents=True)
    shutil.copytree(analyzed, second, symlinks=True)
    res = report.build_report([analyzed, second], tmp_path / "two", walk=False, forces=False, events=False,
                              figures=["VvsR-1mHzXXs", "DvsShear-all3-both", "dffangVSr-all"], dpi=50)
    assert all(f["status"] == "real" for f in res["figures"] if f["status"] != "skipped")
    num = pd.read_csv(res["numbers"]).set_index("quantity")
    assert "2 run(s)" in num.loc["D_θθ/γ̇ (all runs)", "note"]
    md = Path(res["report"]).read_text()
    assert "rates/f~2" in md and "Only one run was given" not in md


def test_bad_run_dir_is_a_clear_error(tmp_path):
    args = parse([str(tmp_path / "nope"), "--out", str(tmp_path / "o")])
    with pytest.raises(FileNotFoundError, match="no such directory"):
        args.func(args)
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "run.yaml").write_text("frame_dt: 1.0\n")
    with pytest.raises(FileNotFoundError, match="couette analyze"):
        report.load_run(tmp_path / "r")


def test_report_rule_dry_runs_after_the_other_rules(tmp_path):
    """workflow/rules/report.smk included after common/scene/analysis: `snakemake -n` plans the report job."""
    (tmp_path / "workflow").symlink_to(REPO / "workflow")
    (tmp_path / "Snakefile").write_text(
        'configfile: "workflow/config.yaml"\n'
        + "".join(f'include: "workflow/rules/{r}.smk"\n' for r in ("common", "scene", "analysis", "report"))
        + 'rule all:\n    default_target: True\n    input:\n        "results/report/report.md"\n')
    proc = dry_run(["-n", "-p", "--cores", "1", "--config", "runs=[tiny]"], cwd=tmp_path,
                   env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "rule report:" in proc.stdout and "report results/tiny --out results/report" in proc.stdout


def test_bin_mean_of_d_over_rate_weights_every_band_bin_alike():
    from types import SimpleNamespace

    from postproc.report.numbers import _shear_rows

    r_lo = np.arange(0.0, 12.0)
    rate = 0.05 * np.exp(-0.6 * r_lo)
    k_rr = 0.06 + 0.01 * r_lo  # D_rr / rate rises with r, as in band
    d = pd.DataFrame(dict(r_lo=r_lo, r_hi=r_lo + 1, shear_rate=rate, D_rr=k_rr * rate, D_tt=0.25 * rate,
                          D_rt=0.0 * rate))
    for c in ("rr", "tt", "rt"):
        d[f"D_{c}_lo"], d[f"D_{c}_hi"] = 0.9 * d[f"D_{c}"], 1.1 * d[f"D_{c}"]

    fits = fit_shear_scaling(d)
    fits.insert(0, "method", "msd")
    rows = pd.DataFrame(_shear_rows([SimpleNamespace(diff=d, shear_fits=fits, boot=None)])).set_index("quantity")
    band = (r_lo >= 2) & (r_lo + 0.5 < 7.5)  # bins 2-3 ... 6-7
    assert rows.loc["D_rr/γ̇, mean over bins 2 ≤ r < 7.5 d", "simulated_value"] == pytest.approx(k_rr[band].mean())
    assert rows.loc["D_θθ/γ̇, mean over bins 2 ≤ r < 7.5 d", "simulated_value"] == pytest.approx(0.25)
    slope = float(rows.loc["D_rr/γ̇ (one run, f = 1 mHz)", "simulated_value"])
    assert slope < k_rr[band].mean() - 0.005  # the through-0 slope leans on the large rates near the wheel


def test_far_field_means_leave_out_the_grains_in_the_notches():
    """The bins below r = 0 (grains in the wheel's notches) and past R_o - R_i (in the ring's) move with the teeth:
    'φ_min next to the wheel' is the first bin in the flow, and the r >= 3 d means stop at the ring."""
    from types import SimpleNamespace

    import numpy as np
    import pandas as pd

    from postproc.report import numbers as N
    from postproc.report.numbers_beyond_d import _angle_rows

    r = np.arange(-1.0, 8.0)  # bins -1..0 (wheel notches) to 7..8; the ring's teeth at r = 7 d
    phi = np.where(r < 0, 0.0, np.where(r >= 7, -80.0, -30.0))
    pm = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, phi_min_deg=phi, phi_min_lo=phi - 1, phi_min_hi=phi + 1))
    drt = np.where(r >= 7, 1e-3, -1e-6)
    diff = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, D_rt=drt, D_rt_lo=drt - 1e-7, D_rt_hi=drt + 1e-7, D_rr=1e-4,
                             alpha_rr=1.0, alpha_tt=1.0))
    run = SimpleNamespace(phi_min=pm, diff=diff, gk=None, chains=None, boot=None,
                          meta=dict(wheel_radius=8.0, ring_radius=15.0, diameter=1.0))
    rows = {row["quantity"]: row["simulated_value"] for row in _angle_rows([run]) + N._drt_rows([run])}
    assert rows["φ_min next to the wheel (0<r<1 d)"] == -30.0
    assert rows["φ_min away from the wheel (mean over the diffusive bins r ≥ 3 d)"] == -30.0
    assert rows["D_rθ away from the wheel (diffusive bins r ≥ 3 d, MSD)"] == -1e-6


def test_far_field_means_stop_at_the_first_caged_bin():
    """Bins whose MSD grows as t^0.55 over the fit window (caged) carry a cage's shape, not a diffusion angle: the
    far-field φ_min and D_rθ (MSD and cross-correlation) average the diffusive bins from 3 d out to the first caged
    one, whichever exponent drops first, and the ring's boundary layer past it (alpha back near 1) stays out too."""
    from types import SimpleNamespace

    import numpy as np
    import pandas as pd

    from postproc.report import numbers as N
    from postproc.report.numbers_beyond_d import _angle_rows

    r = np.arange(0.0, 14.0)
    caged = r >= 7
    alpha = np.where(caged, 0.55, 1.0)
    alpha[-1] = 0.95  # the bin at the ring
    phi = np.where(caged, -60.0, 3.0)
    drt = np.where(caged, 5e-6, -1e-5)
    phi[r == 6], drt[r == 6] = -40.0, 9e-5  # 6 d: only its tangential exponent is low, so it is caged
    pm = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, phi_min_deg=phi, phi_min_lo=phi - 1, phi_min_hi=phi + 1))
    diff = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, D_rt=drt, D_rt_lo=drt - 1e-7, D_rt_hi=drt + 1e-7, D_rr=1e-4,
                             alpha_rr=alpha, alpha_tt=np.where(r == 6, 0.7, alpha)))
    gk = pd.DataFrame(dict(r_lo=r + 1e-12, r_hi=r + 1, D_rt=2 * drt, D_rt_lo=2 * drt - 1e-7, D_rt_hi=2 * drt + 1e-7))
    run = SimpleNamespace(phi_min=pm, diff=diff, gk=gk, chains=None, boot=None, gk_boot=None,
                          meta=dict(wheel_radius=8.0, ring_radius=22.0, diameter=1.0))
    rows = {row["quantity"]: row for row in _angle_rows([run]) + N._drt_rows([run])}
    phi_row = rows["φ_min away from the wheel (mean over the diffusive bins r ≥ 3 d)"]
    assert phi_row["simulated_value"] == pytest.approx(3.0) and "caged" in phi_row["note"]
    assert rows["D_rθ away from the wheel (diffusive bins r ≥ 3 d, MSD)"]["simulated_value"] == pytest.approx(-1e-5)
    gk_row = rows["D_rθ away from the wheel (diffusive bins r ≥ 3 d, cross-correlation)"]
    assert gk_row["simulated_value"] == pytest.approx(-2e-5)  # the MSD table's bins, matched to 1e-9 d
    # a NaN exponent or a flagged bin ends the band like a caged one; no exponents at all: no diffusive bin
    from postproc.tables import diffusive_band

    meta = run.meta
    assert diffusive_band(diff.assign(alpha_rr=np.where(r == 5, np.nan, alpha)), meta).sum() == 2  # 3, 4 d
    assert diffusive_band(diff.assign(flag=np.where(r == 4, "few_grains", "ok")), meta).sum() == 1  # 3 d
    assert not diffusive_band(diff.drop(columns=["alpha_rr", "alpha_tt"]), meta).any()
