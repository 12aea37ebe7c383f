"""Start the engine and run one stage's deck with it: MPI discovery (the mpich wheel's libmpi.so.12), the
engine binaries (the lammps wheel's `lmp`, Debian's `liggghts`), the launch command, and `run_stage`, which
checks that the stage really finished.

A LAMMPS ERROR fails the stage with LAMMPS's own line; a stage that exits 0 but stops early
(fewer steps than asked, atoms lost) fails too. An MPI start-up failure (no engine banner) is retried.
`run_stage` returns a plain, JSON-serialisable record (wall seconds, steps, atoms, atom-steps per second).
The wheel's liblammps.so needs the mpich wheel's libmpi.so.12: `lmp` finds it by itself, the in-process
`lammps.lammps()` does after `load_mpi()`; no LD_LIBRARY_PATH is needed for one rank.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from importlib import metadata
from pathlib import Path

from ..rundir import ENGINES
from .errors import CheckFailed, LammpsError
from .logs import error_hint, error_line, mpi_startup_failed, parse_log, startup_line

LAUNCHERS = ("mpirun", "srun")


def mpi_library_dir() -> Path:
    """The folder holding the mpich wheel's libmpi.so.12.

    Returns
    -------
    Path
        The library folder.

    Raises
    ------
    LammpsError
        The mpich wheel is not installed or has no libmpi.so.
    """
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
    """An in-process LAMMPS instance (python module), with MPI found from the mpich wheel.

    Parameters
    ----------
    *cmdargs : str
        LAMMPS command-line arguments (default: -log none -screen none).

    Returns
    -------
    lammps.lammps
        The instance; its caller closes it.
    """
    load_mpi()
    import lammps  # import after libmpi is loaded

    return lammps.lammps(cmdargs=list(cmdargs) or ["-log", "none", "-screen", "none"])


def _bin(name: str) -> str:
    here = Path(sys.prefix) / "bin" / name
    if here.exists():
        return str(here)
    found = shutil.which(name)
    if not found:
        raise LammpsError(f"{name} not found in {here.parent} or on PATH; install the project (pip install .)")
    return found


def engine_binary(engine: str = "lammps") -> str:
    """The executable of an engine: the lammps wheel's `lmp`, or Debian's /usr/bin/liggghts.

    Parameters
    ----------
    engine : str
        lammps, or liggghts for the Debian package's binary.

    Returns
    -------
    str
        The executable's path.

    Raises
    ------
    LammpsError
        The executable is not found.
    ValueError
        An unknown engine.
    """
    if engine == "lammps":
        return _bin("lmp")
    if engine == "liggghts":
        found = shutil.which("liggghts") or ("/usr/bin/liggghts" if Path("/usr/bin/liggghts").exists() else None)
        if not found:
            raise LammpsError("engine liggghts: /usr/bin/liggghts not found; install it with apt-get install liggghts")
        return found
    raise ValueError(f"engine = {engine!r}: must be one of {', '.join(ENGINES)}")


def lammps_command(ranks: int = 1, launcher: str = "mpirun", engine: str = "lammps") -> list[str]:
    """The command line that starts the engine (LAMMPS by default) on `ranks` MPI ranks.

    With mpirun on more than one rank, the mpich wheel's library folder is appended to LD_LIBRARY_PATH in
    os.environ.

    Parameters
    ----------
    ranks : int
        MPI ranks (>= 1).
    launcher : str
        mpirun or srun (used when ranks > 1).
    engine : str
        lammps or liggghts.

    Returns
    -------
    list of str
        The command, without the deck's arguments.

    Raises
    ------
    ValueError
        ranks is not an integer >= 1, or an unknown launcher or engine.
    """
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


STARTUP_ATTEMPTS = 3  # MPI start-ups that fail before the engine's banner are retried this often


class Progress:
    """Turns LAMMPS thermo lines into 'couette: <stage> step S/N (p%), ETA t s' lines, at most every 10%.

    Parameters
    ----------
    stage : str
        The stage's name, for the lines.
    total : int or None
        The stage's final timestep (None or 0: no progress lines).
    t0 : float
        The stage's start on time.perf_counter's clock, wall seconds.
    """

    def __init__(self, stage: str, total: int | None, t0: float):
        self.stage, self.total, self.t0 = stage, total, t0
        self.first: int | None = None
        self.last = 0
        self.next_pct = 10

    def update(self, line: str) -> str | None:
        """Read one screen line; a progress line when it is a thermo line past the next tenth of the stage.

        Parameters
        ----------
        line : str
            A line of the engine's screen output.

        Returns
        -------
        str or None
            'couette: <stage> step S/N (p%), E s elapsed, ETA t s' (wall seconds), or None.
        """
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


def _launch(cmd: list[str], run_dir: Path, echo: bool, progress: Progress) -> tuple[int, str]:
    """Run the engine, echoing its screen and progress lines; returns (exit code, screen text)."""
    # one thread per MPI rank: the decks use no OpenMP styles, but LAMMPS starts OMP_NUM_THREADS threads per
    # rank, and Snakemake sets that to the rule's threads (= ranks): 2 ranks x 2 threads on 2 cores
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.Popen(cmd, cwd=run_dir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace",
                            env=env)
    screen = []
    assert proc.stdout is not None
    with _engine_stops_with_us(proc):
        for line in proc.stdout:
            screen.append(line)
            if echo:
                sys.stdout.write(line)
            note = progress.update(line)
            if note:
                sys.stdout.write(note + "\n")
                sys.stdout.flush()
        return proc.wait(), "".join(screen)


@contextlib.contextmanager
def _engine_stops_with_us(proc: subprocess.Popen):
    """While the engine runs, a SIGTERM to this process (a scheduler's or a user's `kill`) stops the engine too
    (SIGTERM to mpirun, which stops its ranks; SIGKILL after 30 s) and then exits with status 143; without this
    the engine would run on, orphaned and outside the run lock. Only the main thread can set signal handlers:
    elsewhere (benchmark threads) nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    except BaseException:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_stage(run_dir: str | Path, stage: str, ranks: int = 1, launcher: str = "mpirun",
              expect_steps: int | None = None, expect_atoms: int | None = None, echo: bool = True,
              engine: str = "lammps", total_steps: int | None = None) -> dict:
    """Run in.<stage>.lmp in run_dir, writing log.<stage>.lammps; raise unless the stage completed.

    Parameters
    ----------
    run_dir : str or Path
        A rendered run directory.
    stage : str
        prepare, shear, produce (or resume: in.resume.lmp).
    ranks, launcher : int, str
        MPI ranks and launcher (mpirun or srun) when ranks > 1.
    expect_steps : int, optional
        The stage's final timestep (steps), checked against the last thermo line.
    expect_atoms : int, optional
        The atom count every thermo line must show (no grain lost).
    echo : bool
        Echo the engine's screen output.
    engine : str
        lammps or liggghts.
    total_steps : int, optional
        The final timestep for progress lines when it is not checked (shear: at most this).

    Returns
    -------
    dict
        {"stage", "wall_s" (wall seconds), "steps" (sum over the log's loops), "atoms" (last loop's),
        "atom_steps_per_s" (atom-steps per loop second; None without loop time)}: JSON-serialisable.

    Raises
    ------
    LammpsError
        The engine failed (its own ERROR line in the message) or stopped early; CheckFailed when its error
        names a blow-up or NaN positions, or grains were lost.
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
            print(f"couette: {stage}: MPI failed to start ({startup_line(screen_text)}); "
                  f"retrying ({attempt + 1}/{STARTUP_ATTEMPTS})", flush=True)
            time.sleep(2.0 * attempt)
    wall = time.perf_counter() - t0
    log_text = log.read_text(errors="replace") if log.exists() else ""  # engines may print stray bytes
    err = error_line(log_text, screen_text)
    if rc != 0 or err:
        tail = "\n".join(screen_text.splitlines()[-5:])
        hint = error_hint(err or "")  # a hint names a blow-up or NaN positions: the scene's physics, not the machine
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
    return {"stage": stage, "wall_s": wall, "steps": steps, "atoms": natoms, "atom_steps_per_s": rate}
