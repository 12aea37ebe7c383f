"""LAMMPS restart files read in-process: the timestep one holds, the newest readable of an alternating pair."""
from __future__ import annotations

import os
from pathlib import Path

from ..rundir import RESUME_FILES
from .errors import LammpsError
from .launch import lammps_library


def restart_step(path: Path) -> int:
    """The timestep stored in a LAMMPS restart file (read in-process).

    Parameters
    ----------
    path : Path
        The restart file (its name: letters, digits, '.', '_' and '-' only).

    Returns
    -------
    int
        The timestep.

    Raises
    ------
    LammpsError
        The name holds other characters; LAMMPS's own exception when the file is unreadable.
    """
    lmp = lammps_library("-log", "none", "-screen", "none")
    here = os.getcwd()
    try:  # by its bare name from its own folder: a path with a space, '#' or '$' would be split or expanded
        os.chdir(Path(path).parent)
        lmp.command(f"read_restart {_bare_name(Path(path).name)}")
        return int(lmp.extract_global("ntimestep"))
    finally:
        os.chdir(here)
        lmp.close()


def _bare_name(name: str) -> str:
    if not all(c.isalnum() or c in "._-" for c in name):
        raise LammpsError(f"restart file name {name!r}: only letters, digits, '.', '_' and '-' reach a LAMMPS command")
    return name


def latest_restart(run_dir: Path, names: tuple[str, ...] = RESUME_FILES) -> tuple[str, int]:
    """The newest restart of a stage's alternating pair that LAMMPS can read.

    Parameters
    ----------
    run_dir : Path
        Where the stage wrote them.
    names : tuple of str
        The pair: RESUME_FILES (production, the default) or rundir.SHEAR_RESTARTS.

    Returns
    -------
    name : str
        Its file name (one of `names`).
    step : int
        Its timestep.

    Raises
    ------
    LammpsError
        None of them is readable.
    """
    found = []
    for name in names:
        p = run_dir / name
        if p.is_file() and p.stat().st_size > 0:
            try:
                found.append((restart_step(p), name))
            except Exception:  # a restart cut short by the kill: fall back to the other one
                continue
    if not found:
        raise LammpsError(f"{run_dir}: no readable restart ({', '.join(names)}) to resume from")
    step, name = max(found)
    return name, step
