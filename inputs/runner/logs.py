"""Reading LAMMPS / LIGGGHTS logs and screens: thermo steps and atom counts, loop times and CPU seconds, the
engine's own error line, the shear stage's steady-state verdict, MPI start-up failures.

Times are wall seconds of the engine's own accounting ('Loop time of T on P procs for N steps with A atoms').
"""
from __future__ import annotations

import re

from .errors import LammpsError

THERMO_HEADER = re.compile(r"^\s*Step\s")
_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_CPU_USE = re.compile(r"^([0-9.]+)% CPU use")


def error_line(*texts: str) -> str | None:
    """LAMMPS's own error line ('ERROR: ...' or 'ERROR on proc N: ...'), or a couette deck check's.

    Parameters
    ----------
    *texts : str
        Logs or screen outputs, searched in order.

    Returns
    -------
    str or None
        The first line starting with ERROR, stripped; None if there is none.
    """
    for text in texts:
        for line in text.splitlines():
            if line.startswith("ERROR"):
                return line.strip()
    return None


def error_hint(error: str) -> str:
    """What a LAMMPS error usually means in this scene.

    Parameters
    ----------
    error : str
        An error line (error_line).

    Returns
    -------
    str
        ' -- ' and the likely cause with the config fields to change, or '' when it names no blow-up or NaN
        positions.
    """
    if "Lost atoms" in error or "Fix halt condition" in error or "keflow" in error:
        return (" -- the grains blew up: the time step is probably too large for the stiffness "
                "(lower time.dt_over_tc or contact.kn), or the packing was created overlapping; in the prepare "
                "stage also a growth too fast for the time step (protocol.grow_steps are steps: at a smaller "
                "time.dt_over_tc the same steps grow the grains in less time, so raise grow_steps with it)")
    if "Out of range atoms" in error or "Non-numeric" in error or "nan" in error.lower():
        return " -- positions became NaN or infinite: the integration is unstable (lower time.dt_over_tc)"
    return ""


def parse_log(text: str) -> dict:
    """Thermo steps, atom counts, loop timings and CPU seconds of a log, and whether the engine reached its end.

    Parameters
    ----------
    text : str
        A whole log of either engine, as read from log.<stage>.lammps.

    Returns
    -------
    dict
        "last_step" and "first_step" (int or None: the last and first thermo lines' timesteps), "atoms" (set of
        int: atom counts seen in thermo), "loops" (list of (loop wall seconds, steps, atoms), one per 'Loop time' line), "cpu_s" (sum
        over loops of T x procs x '% CPU use' / 100, CPU seconds), "finished" (bool: 'Total wall time' seen).
    """
    steps, atoms, loops = [], set(), []
    cpu_s, pending = 0.0, None  # pending: (loop s, procs) of a Loop line whose '% CPU use' line is still to come
    cols = None
    for line in text.splitlines():
        if THERMO_HEADER.match(line):
            cols = line.split()
            continue
        m = _LOOP.match(line)
        if m:
            loops.append((float(m.group(1)), int(m.group(3)), int(m.group(4))))
            pending = (float(m.group(1)), int(m.group(2)))
            cols = None
            continue
        if pending is not None:
            c = _CPU_USE.match(line)
            if c:
                cpu_s += pending[0] * pending[1] * float(c.group(1)) / 100.0
                pending = None
                continue
        if cols:
            parts = line.split()
            if len(parts) == len(cols) and parts[0].lstrip("-").isdigit():
                steps.append(int(parts[0]))
                if "Atoms" in cols:
                    atoms.add(int(float(parts[cols.index("Atoms")])))
            else:
                cols = None
    return {"last_step": steps[-1] if steps else None, "first_step": steps[0] if steps else None, "atoms": atoms,
            "loops": loops, "cpu_s": cpu_s, "finished": "Total wall time" in text}


def loop_totals(text: str) -> dict:
    """Sums over a log's loops ('Loop time of T on P procs for N steps with A atoms').

    Parameters
    ----------
    text : str
        A log; parse_log reads its Loop and '% CPU use' lines.

    Returns
    -------
    dict
        steps (sum N), atom_steps (sum N A), loop_s (sum T, wall seconds), cpu_s (CPU seconds, parse_log),
        n_atoms (last loop's A), atom_steps_per_s (atom_steps / loop_s; None without any loop time).
    """
    info = parse_log(text)
    loops = info["loops"]
    loop_s = sum(t for t, _, _ in loops)
    atom_steps = sum(n * a for _, n, a in loops)
    return {"steps": sum(n for _, n, _ in loops), "atom_steps": atom_steps, "loop_s": loop_s,
            "cpu_s": info["cpu_s"], "n_atoms": loops[-1][2] if loops else 0,
            "atom_steps_per_s": atom_steps / loop_s if loop_s > 0 else None}


def stopped_part_s(log_text: str, step: int, atoms: int, rate: float | None) -> float:
    """The loop seconds a stopped shear deck spent on its first `step` steps (what a resume does not run again).

    Runs that ended at or before `step` count with their 'Loop time'; the steps past them up to `step` (a run the
    stop cut short has no Loop line, nor has an interrupted resume's, whose log the next one overwrites) count at
    `rate`. The deck's start-up and the steps it ran past `step`, which the resume repeats, are not counted.

    Parameters
    ----------
    log_text : str
        The stopped deck's log.
    step : int
        The restart's timestep S the shear resumes from.
    atoms : int
        Atoms in the run.
    rate : float or None
        Atom-steps per loop second to count the remaining steps at (None: they count 0).

    Returns
    -------
    float
        Seconds.
    """
    done_s, done_steps = 0.0, 0
    for loop_s, n, _ in parse_log(log_text)["loops"]:
        if done_steps + n > step:
            break
        done_s, done_steps = done_s + loop_s, done_steps + n
    return done_s + ((step - done_steps) * atoms / rate if rate else 0.0)


def with_stopped_part(result: dict, stopped_text: str, step: int, atoms: int) -> dict:
    """A resumed shear deck's record made the whole shear's: the stopped deck's share up to `step` added.

    Parameters
    ----------
    result : dict
        The resumed deck's record: wall_s (seconds), steps (its own, from `step` on), atom_steps_per_s (per loop
        second, or None when it ran no step).
    stopped_text : str
        The stopped deck's log.
    step : int
        The timestep S the shear resumed from.
    atoms : int
        Atoms in the run.

    Returns
    -------
    dict
        `result` with wall_s + stopped_part_s, steps + S, atom_steps_per_s over both parts (the stopped part's
        cut steps at the resumed deck's rate, or at the stopped deck's own when the resume ran none), and
        stopped_part_s (stopped_part_s's seconds).
    """
    rate = result["atom_steps_per_s"] or loop_totals(stopped_text)["atom_steps_per_s"]
    before = stopped_part_s(stopped_text, step, atoms, rate)
    loop_s = before + (result["steps"] * atoms / rate if rate else 0.0)
    steps = result["steps"] + step
    return {**result, "wall_s": result["wall_s"] + before, "steps": steps,
            "atom_steps_per_s": steps * atoms / loop_s if loop_s > 0 else None, "stopped_part_s": before}


_STEADY = re.compile(r"^COUETTE STEADY at step (\d+): chunk-mean torque (\S+) vs (\S+), pressure (\S+)", re.M)
_NOT_STEADY = re.compile(r"^COUETTE NOT STEADY after (\d+) steps", re.M)


def steady_state(log_text: str) -> dict:
    """The shear stage's verdict, from the deck's last COUETTE STEADY / NOT STEADY line.

    Parameters
    ----------
    log_text : str
        The shear stage's log.

    Returns
    -------
    dict
        'steady' (bool) and 'step' (timestep of the verdict); when steady also 'torque' and
        'torque_previous_chunk' (chunk-mean wheel torque, force d) and 'pressure' (chunk-mean 2D grain
        pressure, force per d), in sim units.

    Raises
    ------
    LammpsError
        The log holds no verdict.
    """
    found = [(m.start(), m) for pattern in (_STEADY, _NOT_STEADY) for m in pattern.finditer(log_text)]
    if not found:
        raise LammpsError("the shear log holds no steady-state verdict (COUETTE STEADY / NOT STEADY line)")
    m = max(found, key=lambda f: f[0])[1]  # the last: a shear sheared on (runner.extend) appends its chunks' logs
    if m.re is _STEADY:
        return {"steady": True, "step": int(m.group(1)), "torque": float(m.group(2)),
                "torque_previous_chunk": float(m.group(3)), "pressure": float(m.group(4))}
    return {"steady": False, "step": int(m.group(1))}


# MPI start-up failures seen with the mpich wheel (UCX/OFI under srun, ~3 in 8 job starts on one
# machine): the engine never printed its banner, so the stage can simply be started again.
_MPI_STARTUP = re.compile(r"PMPI_Init|MPI_Init|MPIR_Init|MPID_Init|UCX\s+ERROR|ucp_|invalid bandwidth|"
                          r"OFI\s+(?:call|poll)|PMI2?_|pmi(?:2)?\s+(?:server|proxy)|HYDU_|HYD_pmcd", re.I)


def mpi_startup_failed(screen_text: str) -> bool:
    """True when the run died in MPI start-up: an MPI init error and no engine banner ('LAMMPS (' / 'LIGGGHTS (').

    Parameters
    ----------
    screen_text : str
        The engine's screen output (stdout and stderr).

    Returns
    -------
    bool
        Whether the engine never started (a retry loses nothing).
    """
    started = "LAMMPS (" in screen_text or "LIGGGHTS (" in screen_text
    return not started and bool(_MPI_STARTUP.search(screen_text))


def startup_line(screen_text: str) -> str:
    """The screen line naming the MPI start-up failure (at most 160 characters), or 'no banner'.

    Parameters
    ----------
    screen_text : str
        What the engine printed, for mpi_startup_failed's match.

    Returns
    -------
    str
        The line.
    """
    for line in screen_text.splitlines():
        if _MPI_STARTUP.search(line):
            return line.strip()[:160]
    return "no banner"


_IMBALANCE = re.compile(r"^\s*initial/final imbalance factor\s*=\s*(\S+)\s+(\S+)", re.M)


def balance_factors(text: str) -> list[tuple[float, float]]:
    """(initial, final) max/mean atoms per rank of each `balance` command in a log (tiled layout).

    Parameters
    ----------
    text : str
        A log (one without balance lines gives an empty list).

    Returns
    -------
    list of tuple of float
        One (initial, final) imbalance factor pair (dimensionless) per balance command.
    """
    return [(float(a), float(b)) for a, b in _IMBALANCE.findall(text)]
