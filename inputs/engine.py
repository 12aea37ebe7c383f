"""Run rendered decks with LAMMPS from the PyPI wheel, and check that each stage really finished.

A LAMMPS ERROR fails the stage with LAMMPS's own line; a stage that exits 0 but stops early
(fewer steps than asked, atoms lost) fails too. MPI comes from the `mpich` wheel, whose
libmpi.so.12 the wheel's liblammps.so needs: `lmp` finds it by itself, the in-process
`lammps.lammps()` does after `load_mpi()`.
"""
from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

LAUNCHERS = ("mpirun", "srun")
STAGE_OUTPUTS = {
    "prepare": ("prepared.restart", "system.data"),
    "shear": ("steady.restart",),
    "produce": ("traj.dcd", "produced.restart"),  # traj.partial.dcd until complete
}


class LammpsError(RuntimeError):
    """A LAMMPS stage that failed or ended early; the message carries LAMMPS's own line."""


class CheckFailed(LammpsError):
    """A stage whose result a physics check rejects (grains lost or blown up by the stability halt, NaN
    positions, no contact pressure, not steady when required, the inertial-number guard, a packing far above
    jamming): a property of the scene, not of the machine (a missing MPI, a crash or an interrupt stay plain
    LammpsError)."""


def mpi_library_dir() -> Path:
    """The folder holding the mpich wheel's libmpi.so.12."""
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError as exc:
        raise LammpsError("the mpich wheel is not installed: pip install mpich") from exc
    for f in files:
        if f.name.startswith("libmpi.so"):
            return Path(f.locate()).resolve().parent
    raise LammpsError("the mpich wheel has no libmpi.so")


def load_mpi() -> None:
    """Make libmpi.so.12 loadable for an in-process `lammps.lammps()` (no LD_LIBRARY_PATH needed)."""
    lib = mpi_library_dir() / "libmpi.so.12"
    ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)


def lammps_library(*cmdargs: str):
    """An in-process LAMMPS instance (python module), with MPI found from the mpich wheel."""
    load_mpi()
    import lammps  # noqa: PLC0415  (import after libmpi is loaded)

    return lammps.lammps(cmdargs=list(cmdargs) or ["-log", "none", "-screen", "none"])


def _bin(name: str) -> str:
    here = Path(sys.prefix) / "bin" / name
    if here.exists():
        return str(here)
    found = shutil.which(name)
    if not found:
        raise LammpsError(f"{name} not found in {here.parent} or on PATH; install the project (pip install .)")
    return found


ENGINES = ("lammps", "liggghts")


def engine_binary(engine: str = "lammps") -> str:
    """The executable of an engine: the lammps wheel's `lmp`, or Debian's /usr/bin/liggghts."""
    if engine == "lammps":
        return _bin("lmp")
    if engine == "liggghts":
        found = shutil.which("liggghts") or ("/usr/bin/liggghts" if Path("/usr/bin/liggghts").exists() else None)
        if not found:
            raise LammpsError("engine liggghts: /usr/bin/liggghts not found; install it with apt-get install liggghts")
        return found
    raise ValueError(f"engine = {engine!r}: must be one of {', '.join(ENGINES)}")


def lammps_command(ranks: int = 1, launcher: str = "mpirun", engine: str = "lammps") -> list[str]:
    """The command line that starts the engine (LAMMPS by default) on `ranks` MPI ranks."""
    if not isinstance(ranks, int) or ranks < 1:
        raise ValueError(f"ranks = {ranks!r}: must be an integer >= 1")
    if launcher not in LAUNCHERS:
        raise ValueError(f"launcher = {launcher!r}: must be one of {', '.join(LAUNCHERS)}")
    lmp = engine_binary(engine)
    if ranks == 1:
        return [lmp]
    if launcher == "srun":
        return ["srun", "-n", str(ranks), lmp]
    env_dir = str(mpi_library_dir())
    os.environ["LD_LIBRARY_PATH"] = ":".join(p for p in (os.environ.get("LD_LIBRARY_PATH"), env_dir) if p)
    return [_bin("mpirun"), "-np", str(ranks), lmp]


@dataclass
class StageResult:
    stage: str
    wall_s: float
    steps: int
    atoms: int
    atom_steps_per_s: float | None
    log: Path


_THERMO_HEADER = re.compile(r"^\s*Step\s")


class Progress:
    """Turns LAMMPS thermo lines into 'couette: <stage> step S/N (p%), ETA t s' lines, at most every 10%."""

    def __init__(self, stage: str, total: int | None, t0: float):
        self.stage, self.total, self.t0 = stage, total, t0
        self.first: int | None = None
        self.last = 0
        self.next_pct = 10

    def update(self, line: str) -> str | None:
        parts = line.split()
        if not self.total or len(parts) < 2 or not parts[0].isdigit():
            return None
        step = int(parts[0])
        if self.first is None or step < self.last:  # first line, or the clock was reset (reset_timestep 0)
            self.first = self.last = step
            self.next_pct = 10
            return None
        self.last = step
        if step > self.total:  # a thermo line before the stage's own clock starts (LIGGGHTS' `run 0`)
            return None
        pct = 100.0 * step / self.total
        if pct + 1e-9 < self.next_pct:
            return None
        self.next_pct = (int(pct) // 10 + 1) * 10
        elapsed = time.perf_counter() - self.t0
        done = max(step - self.first, 1)
        eta = elapsed * (self.total - step) / done
        return f"couette: {self.stage} step {step}/{self.total} ({pct:.0f}%), {elapsed:.0f} s elapsed, ETA {eta:.0f} s"
_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def _error_line(*texts: str) -> str | None:
    """LAMMPS's own error line ('ERROR: ...' or 'ERROR on proc N: ...'), or a couette deck check's."""
    for text in texts:
        for line in text.splitlines():
            if line.startswith("ERROR"):
                return line.strip()
    return None


def _hint(error: str) -> str:
    """What a LAMMPS error usually means in this scene."""
    if "Lost atoms" in error or "Fix halt condition" in error or "keflow" in error:
        return (" -- the grains blew up: the time step is probably too large for the stiffness "
                "(lower time.dt_over_tc or contact.kn), or the packing was created overlapping; in the prepare "
                "stage also a growth too fast for the time step (protocol.grow_steps are steps: at a smaller "
                "time.dt_over_tc the same steps grow the grains in less time, so raise grow_steps with it)")
    if "Out of range atoms" in error or "Non-numeric" in error or "nan" in error.lower():
        return " -- positions became NaN or infinite: the integration is unstable (lower time.dt_over_tc)"
    return ""


def parse_log(text: str) -> dict:
    """Last thermo step, atom counts seen in thermo, loop timings, and whether LAMMPS reached its end."""
    steps, atoms, loops = [], set(), []
    cols = None
    for line in text.splitlines():
        if _THERMO_HEADER.match(line):
            cols = line.split()
            continue
        m = _LOOP.match(line)
        if m:
            loops.append((float(m.group(1)), int(m.group(3)), int(m.group(4))))
            cols = None
            continue
        if cols:
            parts = line.split()
            if len(parts) == len(cols) and parts[0].lstrip("-").isdigit():
                steps.append(int(parts[0]))
                if "Atoms" in cols:
                    atoms.add(int(float(parts[cols.index("Atoms")])))
            else:
                cols = None
    return {"last_step": steps[-1] if steps else None, "atoms": atoms, "loops": loops,
            "finished": "Total wall time" in text}


_STEADY = re.compile(r"^COUETTE STEADY at step (\d+): chunk-mean torque (\S+) vs (\S+), pressure (\S+)", re.M)
_NOT_STEADY = re.compile(r"^COUETTE NOT STEADY after (\d+) steps", re.M)


def steady_state(log_text: str) -> dict:
    """The shear stage's verdict: {'steady': bool, 'step': int, 'torque': float, 'pressure': float}."""
    m = _STEADY.search(log_text)
    if m:
        return {"steady": True, "step": int(m.group(1)), "torque": float(m.group(2)),
                "torque_previous_chunk": float(m.group(3)), "pressure": float(m.group(4))}
    m = _NOT_STEADY.search(log_text)
    if m:
        return {"steady": False, "step": int(m.group(1))}
    raise LammpsError("the shear log holds no steady-state verdict (COUETTE STEADY / NOT STEADY line)")


# MPI start-up failures seen with the mpich wheel (UCX/OFI under srun, ~3 in 8 job starts on one
# machine): the engine never printed its banner, so the stage can simply be started again.
STARTUP_ATTEMPTS = 3
_MPI_STARTUP = re.compile(r"PMPI_Init|MPI_Init|MPIR_Init|MPID_Init|UCX\s+ERROR|ucp_|invalid bandwidth|"
                          r"OFI\s+(?:call|poll)|PMI2?_|pmi(?:2)?\s+(?:server|proxy)|HYDU_|HYD_pmcd", re.I)


def mpi_startup_failed(screen_text: str) -> bool:
    """True when the run died in MPI start-up: an MPI init error and no engine banner ('LAMMPS (' / 'LIGGGHTS (')."""
    started = "LAMMPS (" in screen_text or "LIGGGHTS (" in screen_text
    return not started and bool(_MPI_STARTUP.search(screen_text))


def _startup_line(screen_text: str) -> str:
    for line in screen_text.splitlines():
        if _MPI_STARTUP.search(line):
            return line.strip()[:160]
    return "no banner"


def _launch(cmd: list[str], run_dir: Path, echo: bool, progress: "Progress") -> tuple[int, str]:
    """Run the engine, echoing its screen and progress lines; returns (exit code, screen text)."""
    # one thread per MPI rank: the decks use no OpenMP styles, but LAMMPS starts OMP_NUM_THREADS threads per
    # rank, and Snakemake sets that to the rule's threads (= ranks): 2 ranks x 2 threads on 2 cores
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.Popen(cmd, cwd=run_dir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace",
                            env=env)
    screen = []
    assert proc.stdout is not None
    for line in proc.stdout:
        screen.append(line)
        if echo:
            sys.stdout.write(line)
        note = progress.update(line)
        if note:
            sys.stdout.write(note + "\n")
            sys.stdout.flush()
    return proc.wait(), "".join(screen)


def run_stage(run_dir: str | Path, stage: str, ranks: int = 1, launcher: str = "mpirun",
              expect_steps: int | None = None, expect_atoms: int | None = None, echo: bool = True,
              engine: str = "lammps", total_steps: int | None = None) -> StageResult:
    """Run in.<stage>.lmp in run_dir, writing log.<stage>.lammps; raise LammpsError unless it completed.

    expect_steps: the stage's final timestep (checked against the last thermo line);
    expect_atoms: the atom count every thermo line must show (no grain lost);
    total_steps: the final timestep for progress lines when it is not checked (shear: at most this).
    """
    run_dir = Path(run_dir)
    deck = run_dir / f"in.{stage}.lmp"
    if not deck.is_file():
        raise FileNotFoundError(f"{deck} does not exist; render the scene first (couette render)")
    log = run_dir / f"log.{stage}.lammps"
    cmd = lammps_command(ranks, launcher, engine) + ["-in", deck.name, "-log", log.name]
    if engine == "lammps":
        cmd.append("-nocite")
    t0 = time.perf_counter()
    for attempt in range(1, STARTUP_ATTEMPTS + 1):
        rc, screen_text = _launch(cmd, run_dir, echo, Progress(stage, total_steps or expect_steps, t0))
        if rc == 0 or not mpi_startup_failed(screen_text):
            break
        if attempt < STARTUP_ATTEMPTS:  # the engine never started: nothing was written, so a retry loses nothing
            print(f"couette: {stage}: MPI failed to start ({_startup_line(screen_text)}); "
                  f"retrying ({attempt + 1}/{STARTUP_ATTEMPTS})", flush=True)
            time.sleep(2.0 * attempt)
    wall = time.perf_counter() - t0
    log_text = log.read_text(errors="replace") if log.exists() else ""  # engines may print stray bytes
    err = _error_line(log_text, screen_text)
    if rc != 0 or err:
        tail = "\n".join(screen_text.splitlines()[-5:])
        hint = _hint(err or "")  # a hint names a blow-up or NaN positions: the scene's physics, not the machine
        raise (CheckFailed if hint else LammpsError)(
            f"LAMMPS stage {stage} failed (exit {rc}) in {run_dir}: {err or tail}{hint}")
    info = parse_log(log_text)
    if not info["finished"]:
        raise LammpsError(f"LAMMPS stage {stage} ended without 'Total wall time' in {log}: the run stopped early")
    if expect_steps is not None and info["last_step"] != expect_steps:
        raise LammpsError(f"LAMMPS stage {stage} stopped at step {info['last_step']}, expected {expect_steps} "
                          f"(a run that ends early with exit code 0, e.g. fix halt): see {log}")
    if expect_atoms is not None and info["atoms"] - {expect_atoms}:
        raise CheckFailed(f"LAMMPS stage {stage} lost grains: thermo shows atom counts {sorted(info['atoms'])}, "
                          f"expected {expect_atoms} throughout: see {log}")
    steps = sum(n for _, n, _ in info["loops"])
    loop_t = sum(t for t, _, _ in info["loops"])
    natoms = info["loops"][-1][2] if info["loops"] else 0
    rate = steps * natoms / loop_t if loop_t > 0 else None
    return StageResult(stage, wall, steps, natoms, rate, log)
