"""Fold what an interrupted resume wrote (traj.resume.dcd, contacts.resume.dump, torque_resume.dat) into the
production's own files, so that a resume survives any number of interrupts at any point.

A resume overwrites produce.a/b.restart with later states while its frames go to traj.resume.dcd; if it is
stopped before its end, the next resume starts from a restart past the end of traj.partial.dcd unless the
tail is folded in first. The fold is idempotent: the tail's first step (the DCD header's ISTART, the first
TIMESTEP / data row of the text files) says where it belongs, every file is replaced atomically, and a tail
is deleted only after it has been folded in, so a kill during the fold is repaired by the next one.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path

from ..rundir import PARTIAL_TRAJECTORY
from .dcd import dcd_frames, dcd_layout, splice_dcd
from .errors import LammpsError

TAILS = ("traj.resume.dcd", "contacts.resume.dump", "torque_resume.dat")


def dcd_first_step(path: Path) -> int:
    """ISTART of a LAMMPS DCD file: the timestep of its first frame.

    Parameters
    ----------
    path : Path
        A LAMMPS DCD file.

    Returns
    -------
    int
        The timestep.
    """
    with open(path, "rb") as f:
        head = f.read(24)
    return struct.unpack("<i", head[12:16])[0]


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".fold.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _dump_blocks(text: str) -> list[tuple[int, str]]:
    """(timestep, block text) of each complete block of a LAMMPS local dump."""
    lines = text.splitlines(keepends=True)
    out, i = [], 0
    while i + 3 < len(lines) and lines[i].startswith("ITEM: TIMESTEP"):
        try:
            step, n = int(lines[i + 1]), int(lines[i + 3])
        except ValueError:
            break
        if i + 9 + n > len(lines):
            break  # a block cut short by the kill
        out.append((step, "".join(lines[i:i + 9 + n])))
        i += 9 + n
    return out


def _fold_contacts(main: Path, tail: Path) -> None:
    blocks = _dump_blocks(tail.read_text())
    if blocks:
        first = blocks[0][0]
        kept = [b for s, b in _dump_blocks(main.read_text()) if s < first] if main.exists() else []
        _atomic_write(main, "".join(kept) + "".join(b for _, b in blocks))
    tail.unlink()


def _fold_torque(main: Path, tail: Path) -> None:
    rows = [l for l in tail.read_text().splitlines(keepends=True) if not l.startswith("#") and l.endswith("\n")]
    rows = [l for l in rows if l.split() and l.split()[0].isdigit()]
    if rows:
        first = int(rows[0].split()[0])
        old = main.read_text().splitlines(keepends=True) if main.exists() else []
        kept = [l for l in old if l.startswith("#") or (l.endswith("\n") and l.split() and l.split()[0].isdigit()
                                                       and int(l.split()[0]) < first)]
        _atomic_write(main, "".join(kept) + "".join(rows))
    tail.unlink()


def fold_resume_tails(run_dir: str | Path, every: int) -> int:
    """Fold an (interrupted or finished) resume's outputs into traj.partial.dcd, contacts.dump, torque_produce.dat.

    Parameters
    ----------
    run_dir : str or Path
        The run directory.
    every : int
        Steps per frame (Scene.frame_every).

    Returns
    -------
    int
        Complete frames in traj.partial.dcd after the fold.

    Raises
    ------
    LammpsError
        The tail's first frame is not on the frame interval, or frames between the partial trajectory's end
        and the tail's start are lost.
    """
    run_dir = Path(run_dir)
    partial, tail = run_dir / PARTIAL_TRAJECTORY["lammps"], run_dir / TAILS[0]
    if tail.exists():
        try:
            dcd_layout(tail)
            n_tail = dcd_frames(tail)
        except (LammpsError, struct.error):  # killed before its first frame: nothing to fold
            n_tail = 0
        if n_tail > 0:
            first = dcd_first_step(tail)
            if first % every:
                raise LammpsError(f"{tail}: first frame at step {first}, not a multiple of the frame interval {every}")
            keep, have = first // every, dcd_frames(partial)
            if have < keep:
                raise LammpsError(f"{partial} holds {have} complete frames but {tail} starts at frame {keep}: "
                                  "frames in between are lost; run the produce stage again")
            splice_dcd(partial, keep, tail, partial, every)
    for name, fold in (("contacts", _fold_contacts), ("torque", _fold_torque)):
        main = run_dir / ("contacts.dump" if name == "contacts" else "torque_produce.dat")
        src = run_dir / (TAILS[1] if name == "contacts" else TAILS[2])
        if src.exists():
            fold(main, src)
    if tail.exists():
        tail.unlink()  # last: until here a kill leaves the tail for the next fold to redo
    return dcd_frames(partial)
