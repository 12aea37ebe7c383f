"""The byte layout of LAMMPS DCD files: header size, frame size, atom count; frame counts, cutting and splicing.

LAMMPS writes DCD as little-endian Fortran records: an 84-byte header record ('CORD' and 20 control
integers: frames, first step, step interval, ..., icntrl[10] = 1 when each frame carries a unit cell),
a title record, an atom-count record; then frames of fixed size (an optional 48-byte cell record, then
x, y, z records of natoms float32 each). So a frame count, a cut or a splice is exact arithmetic on bytes.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path

from .errors import LammpsError

HEADER_RECORD = 84  # bytes in the first record's payload ('CORD' + 20 int32)
CELL_RECORD = 56  # bytes of a frame's unit-cell record with its two 4-byte markers (6 float64)
LAMMPS_HEADER = 92 + 4 + (4 + 2 * 80) + 4 + 12  # 276: CORD record, title record (two 80-byte lines), atom count


def dcd_size(natoms: int, frames: int) -> int:
    """Bytes of a complete LAMMPS DCD file of `frames` frames of `natoms` atoms, each frame with its cell record.

    Parameters
    ----------
    natoms : int
        Atoms per frame.
    frames : int
        Frames in the file.

    Returns
    -------
    int
        The file size, bytes.
    """
    return LAMMPS_HEADER + frames * (CELL_RECORD + 3 * (4 + 4 * natoms + 4))


def dcd_layout(path: Path) -> tuple[int, int, int]:
    """The byte layout of a LAMMPS DCD file.

    Parameters
    ----------
    path : str or Path
        A LAMMPS DCD file (its header and first records are read).

    Returns
    -------
    header : int
        Bytes before the first frame.
    frame : int
        Bytes per frame.
    natoms : int
        Atoms per frame.

    Raises
    ------
    LammpsError
        Not a little-endian DCD file.
    """
    with open(path, "rb") as f:
        head = f.read(4 + HEADER_RECORD + 4)
        if len(head) < 92 or struct.unpack("<i", head[:4])[0] != HEADER_RECORD or head[4:8] != b"CORD":
            raise LammpsError(f"{path}: not a little-endian DCD file (no CORD header)")
        icntrl = struct.unpack("<20i", head[8:88])
        has_cell = icntrl[10] == 1
        (n_title_bytes,) = struct.unpack("<i", f.read(4))
        f.seek(n_title_bytes + 4, os.SEEK_CUR)
        rec = f.read(12)
        natoms = struct.unpack("<3i", rec)[1]
        header = 92 + 4 + n_title_bytes + 4 + 12
    frame = (CELL_RECORD if has_cell else 0) + 3 * (4 + 4 * natoms + 4)
    return header, frame, natoms


def dcd_frames(path: Path) -> int:
    """Number of complete frames in a DCD file (a frame cut short by a kill is not counted).

    Parameters
    ----------
    path : str or Path
        A DCD file, complete or still being written.

    Returns
    -------
    int
        Complete frames.
    """
    return frame_count(path)[0]


def frame_count(path: str | Path) -> tuple[int, int]:
    """Complete frames of a DCD file, and the bytes after the last of them.

    Parameters
    ----------
    path : str or Path
        The DCD file to measure (its size against dcd_layout's).

    Returns
    -------
    frames : int
        Complete frames.
    rest : int
        Bytes after the last complete frame: 0 for a complete file, > 0 when its last frame was cut short (a
        run still writing, or killed).
    """
    path = Path(path)
    header, frame, _ = dcd_layout(path)
    body = max(0, path.stat().st_size - header)
    return body // frame, body % frame


def set_frame_count(f, n: int, first_step: int, every: int) -> None:
    """Rewrite the header of an open DCD file (mode r+b or wb) for n frames from first_step every `every` steps.

    Parameters
    ----------
    f : file object
        The DCD file, open for binary writing.
    n : int
        Frames.
    first_step : int
        Timestep of the first frame.
    every : int
        Steps between frames.
    """
    f.seek(8)
    f.write(struct.pack("<3i", n, first_step, every))
    f.seek(8 + 12)
    f.write(struct.pack("<i", first_step + every * (n - 1)))


def splice_dcd(kept: Path, keep_frames: int, tail: Path, out: Path, every: int) -> int:
    """Write `out` = the first keep_frames frames of `kept` + every complete frame of `tail`.

    Parameters
    ----------
    kept, tail : Path
        LAMMPS DCD files with the same atom count.
    keep_frames : int
        Frames of `kept` to keep (from its start).
    out : Path
        The spliced file (written beside as .splice.tmp, then renamed: `out` may be `kept`).
    every : int
        Steps between frames, written into the header (first step 0).

    Returns
    -------
    int
        The spliced file's frame count.
    """
    h1, fr1, n1 = dcd_layout(kept)
    h2, fr2, n2 = dcd_layout(tail)
    if (fr1, n1) != (fr2, n2):
        raise LammpsError(f"cannot splice {tail} onto {kept}: {n2} atoms per frame vs {n1}")
    n_tail = dcd_frames(tail)
    tmp = out.with_suffix(".splice.tmp")
    with open(kept, "rb") as a, open(tail, "rb") as b, open(tmp, "wb") as o:
        o.write(a.read(h1))
        o.write(a.read(keep_frames * fr1))
        b.seek(h2)
        o.write(b.read(n_tail * fr2))
        total = keep_frames + n_tail
        set_frame_count(o, total, 0, every)
    os.replace(tmp, out)
    return total
