"""The `cross_engine` config key in Snakemake dry runs (no engine runs): the LIGGGHTS twins and the pairs sent
to the report, and the config's validation."""
import json
import re
from pathlib import Path

import pytest
from snakemake_dry import dry_run

REPO = Path(__file__).resolve().parents[1]


# -- the workflow: dry runs and config validation ---------------------------------------------------------


def _snakemake(workdir, *args):
    return dry_run(["-s", str(REPO / "Snakefile"), "--directory", str(workdir), "--cores", "2", "-n", "-p", *args])


def _jobs(text):
    """The dry run's jobs: [{rule, input, output, wildcards, shell}] from `snakemake -n -p` output."""
    jobs = []
    for line in text.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):", line)
        if m:
            jobs.append({"rule": m.group(1)})
            continue
        m = re.match(r"^\s+(input|output|wildcards): (.*)$", line)
        if m and jobs:
            jobs[-1][m.group(1)] = m.group(2)
        elif line.startswith("Shell command: ") and jobs:
            jobs[-1]["shell"] = line[len("Shell command: "):]
    return jobs


def test_dry_run_cross_engine_adds_the_liggghts_twin_and_the_pair_to_the_report(tmp_path):
    proc = _snakemake(tmp_path, "--config", "runs=[tiny]", "cross_engine=[tiny]")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    jobs = _jobs(proc.stdout)
    by = {}
    for j in jobs:
        by.setdefault((j["rule"], j.get("wildcards", "")), j)
    render = by["render", "run=tiny-liggghts"]["shell"]
    assert "render --preset tiny --set run.engine=liggghts --set run.ranks=1 --out results/tiny-liggghts " in render
    assert "--set run.engine=lammps --out results/tiny " in by["render", "run=tiny"]["shell"]
    # each run's production under its engine's rule and trajectory name; analysis reads that trajectory
    twin = by["produce_liggghts", "run=tiny-liggghts"]
    assert twin["output"].startswith("results/tiny-liggghts/traj.dump,") and "--stage produce --ranks 1" in twin["shell"]
    assert by["produce", "run=tiny"]["output"].startswith("results/tiny/traj.dcd,")
    assert ("produce", "run=tiny-liggghts") not in by and ("produce_liggghts", "run=tiny") not in by
    assert by["analyze", "run=tiny-liggghts"]["input"].startswith("results/tiny-liggghts/traj.dump,")
    assert by["analyze", "run=tiny"]["input"].startswith("results/tiny/traj.dcd,")
    assert "traj.dcd" not in " ".join(j.get("output", "") + j.get("input", "") for j in jobs if "tiny-liggghts" in
                                      j.get("wildcards", ""))
    for stage in ("prepare", "shear"):  # LIGGGHTS stages under rules of their own, one rank, mpirun's conventions
        assert "tasks=1, mpi=mpirun" in proc.stdout and f"--stage {stage} --ranks 1 --launcher mpirun" in by[
            f"{stage}_liggghts", "run=tiny-liggghts"]["shell"]
        assert (stage, "run=tiny-liggghts") not in by and (f"{stage}_liggghts", "run=tiny") not in by
    rep = next(j for j in jobs if j["rule"] == "report")
    assert "report results/tiny --out results/report --cross-engine results/tiny results/tiny-liggghts >" in rep["shell"]
    assert "results/tiny-liggghts/analysis/diffusivity.csv" in rep["input"] and "results/tiny/analysis/profile.csv" in rep["input"]


def test_dry_run_global_engine_still_selects_liggghts_for_every_run(tmp_path):
    proc = _snakemake(tmp_path, "--config", "runs=[tiny]", "engine=liggghts")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    jobs = _jobs(proc.stdout)
    rules = [j["rule"] for j in jobs]
    assert {"prepare_liggghts", "shear_liggghts", "produce_liggghts"} <= set(rules)
    assert not {"prepare", "shear", "produce"} & set(rules) and not any("liggghts" in j.get("wildcards", "")
                                                                              for j in jobs)
    assert next(j for j in jobs if j["rule"] == "analyze")["input"].startswith("results/tiny/traj.dump,")
    assert "--cross-engine" not in next(j for j in jobs if j["rule"] == "report")["shell"]


@pytest.mark.parametrize("config, words", [
    (["runs=[tiny]", "cross_engine=[small]"], ["cross_engine: 'small' is not a run of this workflow", "runs: ['tiny']"]),
    (["runs=[tiny]", "engine=liggghts", "cross_engine=[tiny]"], ["cross_engine: with engine: liggghts", "already"]),
])
def test_dry_run_rejects_a_cross_engine_run_that_is_not_a_lammps_run(tmp_path, config, words):
    proc = _snakemake(tmp_path, "--config", *config)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0
    for w in words:
        assert w in text, (w, text[-2000:])
    assert not (tmp_path / "results").exists()


def test_schema_types_cross_engine_and_defaults_it_to_empty():
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    schema = str(REPO / "workflow" / "schemas" / "config.schema.yaml")
    base = {"runs": ["tiny"], "analysis": {"bin_width": 1.0, "fit_window": [5.0, 30.0], "flow_removal": "current"}}
    cfg = json.loads(json.dumps(base))
    validate(cfg, schema)
    assert cfg["cross_engine"] == []
    for bad, words in (("tiny", "is not of type 'array'"), (["tiny", "tiny"], "non-unique"),
                       (["tiny; rm -rf /"], "does not match")):
        with pytest.raises(WorkflowError) as err:
            validate(dict(base, cross_engine=bad), schema)
        assert "cross_engine" in str(err.value) and words in str(err.value), str(err.value)[:500]


def test_dry_run_cross_engine_on_a_seed_sweep_sends_every_pair_to_the_report(tmp_path):
    """Seeds of a sweep in cross_engine: each seed gets its LIGGGHTS twin and the report all pairs, which it pools
    into the seed-ensemble comparison (test_report_pools_seed_pairs_into_an_ensemble_section)."""
    cfg = tmp_path / "seeds.yaml"
    cfg.write_text("runs: []\nsweeps:\n  seeds:\n    preset: tiny\n    rows:\n      - {protocol.seed: 101}\n"
                   "      - {protocol.seed: 202}\n      - {protocol.seed: 303}\n"
                   "cross_engine: ['seeds/seed~101', 'seeds/seed~202', 'seeds/seed~303']\n")
    proc = _snakemake(tmp_path, "--configfile", str(cfg))
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    rep = next(j for j in _jobs(proc.stdout) if j["rule"] == "report")
    pairs = re.findall(r"--cross-engine (\S+) (\S+)", rep["shell"])
    assert pairs == [(f"results/seeds/seed~{s}", f"results/seeds/seed~{s}-liggghts") for s in (101, 202, 303)], rep["shell"]
    produce = {j.get("wildcards") for j in _jobs(proc.stdout) if j["rule"] == "produce_liggghts"}
    assert produce == {f"run=seeds/seed~{s}-liggghts" for s in (101, 202, 303)}, produce
