"""The golden fixtures: what the workflow wrote before a refactor, to compare what it writes after.

Three things, all made through the `couette` command line so every reader and writer is exercised:

- ``decks/<name>/``: the tiny preset rendered with a fixed seed (LAMMPS and LIGGGHTS decks, run.yaml, scene.json);
- ``analysis/``: the CSVs of ``couette analyze`` on a seeded synthetic run (a DCD trajectory and a LAMMPS data file
  written here, with the tiny preset's geometry: lengths in d, frames 1 s of the paper's clock apart);
- ``report/numbers.csv``: ``couette report`` on that analysed run.

Run ``python tests/golden/make_golden.py`` from the repository root to rewrite the fixtures (only when the
outputs are meant to change); tests/test_golden.py calls the same functions and compares.
"""
from __future__ import annotations

import contextlib
import io
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

GOLDEN = Path(__file__).resolve().parent
SEED = 12345
DECKS = {  # fixture folder -> `couette render` arguments
    "tiny": ["--preset", "tiny", "--set", f"protocol.seed={SEED}"],
    "tiny_liggghts": ["--preset", "tiny", "--set", f"protocol.seed={SEED}", "--set", "run.engine=liggghts"],
}
DECK_FILES = ("in.prepare.lmp", "in.shear.lmp", "in.produce.lmp", "run.yaml", "scene.json")
N_FLOW, N_WALL, N_FRAMES = 150, 24, 260  # grains, wheel teeth, frames of the synthetic run
REPORT_ARGS = ["--walkers", "2000", "--figures", "VvsR", "--dpi", "40", "--seed", "0"]


def couette(*args: str) -> None:
    """Run `couette ARGS` through the command line's own entry point (postproc.cli.main) in this process, its
    output captured; raises RuntimeError with that output on failure. In process, the code under test is the
    imported package (the installed one under pytest); a new interpreter per call would only add ~1.5 s of imports."""
    from postproc.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    if rc != 0:
        raise RuntimeError(f"couette {' '.join(args)} failed:\n{out.getvalue()}\n{err.getvalue()}")


def render_decks(out: Path) -> dict:
    """Render every entry of DECKS into out/<name>; returns {name: run dir}."""
    dirs = {}
    for name, args in DECKS.items():
        couette("render", *args, "--out", str(out / name))
        dirs[name] = out / name
    return dirs


def _walk(rng: np.random.Generator, wheel_radius: float, gap: float, frame_dt: float):
    """Seeded polar random walk: positions x, y (frames x grains, d) about (0, 0).

    Radial steps of variance 2 D_rr(r) dt with reflection at 0.3 d and gap - 0.3 d from the wheel; tangential
    steps of variance 2 D_tt(r) dt on top of the flow v(r) = 0.28 exp(-r / 1.5) d/s (r from the wheel surface).
    """
    lo, hi = 0.3, gap - 0.3
    d_rr = lambda r: 0.02 + 0.06 * np.exp(-r / 2.0)  # noqa: E731  (d^2/s)
    d_tt = lambda r: 0.03 + 0.10 * np.exp(-r / 2.0)  # noqa: E731
    flow = lambda r: 0.28 * np.exp(-r / 1.5)  # noqa: E731  (d/s)
    r = np.empty((N_FRAMES, N_FLOW))
    r[0] = rng.uniform(lo, hi, N_FLOW)
    z = rng.standard_normal((N_FRAMES - 1, N_FLOW, 2))
    for k in range(N_FRAMES - 1):  # over frames only: each step's variance depends on the current radius
        x = r[k] + np.sqrt(2 * d_rr(r[k]) * frame_dt) * z[k, :, 0] - lo
        span = hi - lo
        x = np.abs(np.mod(x, 2 * span))
        r[k + 1] = lo + np.where(x > span, 2 * span - x, x)
    R = wheel_radius + r
    ds = np.sqrt(2 * d_tt(r[:-1]) * frame_dt) * z[:, :, 1] + flow(r[:-1]) * frame_dt
    theta = np.vstack([rng.uniform(-np.pi, np.pi, N_FLOW), ds / R[:-1]])
    theta = np.cumsum(theta, axis=0)
    return R * np.cos(theta), R * np.sin(theta)


def _write_data(path: Path, diam: np.ndarray, types: np.ndarray, x0: np.ndarray, y0: np.ndarray, box: float):
    """A LAMMPS data file, atom_style sphere (id type diameter density x y z)."""
    lines = ["LAMMPS data file: golden synthetic run", "", f"{len(diam)} atoms", f"{int(types.max())} atom types", "",
             f"{-box} {box} xlo xhi", f"{-box} {box} ylo yhi", "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
    lines += [f"{i + 1} {t} {d:.6f} 1.0 {x:.9f} {y:.9f} 0.0" for i, (t, d, x, y) in enumerate(zip(types, diam, x0, y0))]
    path.write_text("\n".join(lines) + "\n")


def _write_dcd(path: Path, data: Path, x: np.ndarray, y: np.ndarray) -> None:
    """Frames x atoms positions into a DCD through MDAnalysis's writer (float32, as LAMMPS writes)."""
    import MDAnalysis as mda

    u = mda.Universe(str(data), topology_format="DATA", atom_style="id type diameter density x y z")
    pos = np.zeros((x.shape[1], 3), dtype=np.float32)
    with mda.Writer(str(path), n_atoms=u.atoms.n_atoms) as w:
        for k in range(x.shape[0]):
            pos[:, 0], pos[:, 1] = x[k], y[k]
            u.atoms.positions = pos
            w.write(u.atoms)


def synthetic_run(run_dir: Path, template: Path) -> Path:
    """A run directory with the seeded synthetic trajectory, run.yaml and scene.json of the rendered `template`."""
    run_dir.mkdir(parents=True)
    meta = yaml.safe_load((template / "run.yaml").read_text())
    shutil.copy(template / "scene.json", run_dir / "scene.json")
    rng = np.random.default_rng(SEED)
    R0, gap, dt = float(meta["wheel_radius"]), float(meta["ring_radius"]) - float(meta["wheel_radius"]), meta["frame_dt"]
    xf, yf = _walk(rng, R0, gap, dt)
    ang = np.linspace(0, 2 * np.pi, N_WALL, endpoint=False)
    xw = np.broadcast_to(R0 * np.cos(ang), (N_FRAMES, N_WALL))  # wheel teeth: still (the walk carries the flow)
    yw = np.broadcast_to(R0 * np.sin(ang), (N_FRAMES, N_WALL))
    x, y = np.hstack([xf, xw]), np.hstack([yf, yw])
    flow_types = np.asarray(meta["flow_types"])
    types = np.concatenate([rng.choice(flow_types, N_FLOW, p=[0.75, 0.25]), np.full(N_WALL, meta["wall_types"][0])])
    diam = np.where(types == flow_types[0], 0.84, 1.0)
    diam[N_FLOW:] = 0.913 / 0.46
    _write_data(run_dir / meta["topology"], diam, types, x[0], y[0], box=float(meta["ring_radius"]) + 2)
    _write_dcd(run_dir / meta["trajectory"], run_dir / meta["topology"], x, y)
    meta.update(n_flow=N_FLOW, n_atoms=N_FLOW + N_WALL)
    (run_dir / "run.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
    return run_dir


def build(work: Path) -> dict:
    """Everything the fixtures hold, made under `work`: {"decks": {name: dir}, "analysis": dir, "report": dir}."""
    decks = render_decks(work / "decks")
    run = synthetic_run(work / "synthetic", decks["tiny"])
    couette("analyze", "--config", str(run / "run.yaml"), "--out", str(run / "analysis"))
    couette("report", str(run), "--out", str(work / "report"), *REPORT_ARGS)
    return dict(decks=decks, analysis=run / "analysis", report=work / "report")


def normalised(path: Path, work: Path) -> str:
    """A written file's text with the temporary folder it was made in replaced by a fixed token."""
    return path.read_text().replace(str(work), "<WORK>")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        made = build(Path(tmp))
        for sub in ("decks", "analysis", "report"):
            shutil.rmtree(GOLDEN / sub, ignore_errors=True)
        for name, d in made["decks"].items():
            (GOLDEN / "decks" / name).mkdir(parents=True)
            for f in DECK_FILES:
                shutil.copy(d / f, GOLDEN / "decks" / name / f)
        (GOLDEN / "analysis").mkdir()
        for f in sorted(made["analysis"].glob("*.csv")):
            shutil.copy(f, GOLDEN / "analysis" / f.name)
        (GOLDEN / "report").mkdir()
        (GOLDEN / "report" / "numbers.csv").write_text(normalised(made["report"] / "numbers.csv", Path(tmp)))
    print(f"golden fixtures written under {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
