"""LAMMPS / LIGGGHTS ``dump custom`` text trajectories -> Tracks (lengths in d, polar about the wheel centre).

Columns id [type] x y [z] or xu yu [zu], or scaled xs ys. ``engine="fast"`` (default) parses the text in one
vectorised pass (pyarrow, else the pandas C parser); ``engine="mdanalysis"`` uses MDAnalysis's LAMMPSDUMP reader,
whose subtraction of the box's lower corner is undone here (it needs x, y and z columns). Geometry as
postproc.io: centre, wheel_radius and diameter in the dump's length unit, frame_dt in s, sense +1 counter-clockwise.
"""
from __future__ import annotations

import os
import warnings

import numpy as np
import pandas as pd

from .cartesian import _build, _type_mask, check_finite_positions
from .tracks import Tracks


def _dump_header(path):
    with open(path) as fh:
        head = [fh.readline() for _ in range(9)]
    if not head[0].startswith("ITEM: TIMESTEP") or not head[8].startswith("ITEM: ATOMS"):
        raise ValueError(f"trajectory: {path} is not a LAMMPS dump (expected 'ITEM: TIMESTEP' ... 'ITEM: ATOMS')")
    n_atoms = int(head[3])
    cols = head[8].split()[2:]
    triclinic = len(head[4].split()) > 6
    return n_atoms, cols, triclinic


def _coord_cols(cols):
    for names, scaled in ((("x", "y"), False), (("xu", "yu"), False), (("xs", "ys"), True), (("xsu", "ysu"), True)):
        if all(n in cols for n in names):
            return names, scaled
    raise ValueError(f"trajectory: dump has no coordinate columns (need x y, xu yu, xs ys or xsu ysu); has {cols}")


def read_dump(path: str, *, center, wheel_radius, frame_dt, diameter=1.0, sense=1, types=None,
              engine: str = "fast") -> Tracks:
    """LAMMPS/LIGGGHTS `dump custom` text trajectory to Tracks; atoms sorted by id, filtered by `types`.

    Coordinates are the dump's own (box lower corner not subtracted). The atom count must be constant and the
    timesteps evenly spaced (frame_dt is their spacing on the paper clock).

    Parameters
    ----------
    path : str
        The dump file.
    center : sequence of float
        The wheel centre (x, y) in the dump's length unit.
    wheel_radius : float
        R_i in the dump's length unit.
    frame_dt : float
        Time between frames, in s.
    diameter : float
        The mean grain diameter d in the dump's length unit.
    sense : int
        +1 if the wheel turns counter-clockwise, -1 if clockwise.
    types : sequence, optional
        Atom types to keep (default all).
    engine : str
        "fast" (pyarrow or pandas' C parser) or "mdanalysis" (MDAnalysis's LAMMPSDUMP reader).

    Returns
    -------
    Tracks
        The grains in the cell's polar frame (r in d from the wheel surface, theta in rad, frame_dt in s).

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        When the file is not a dump with coordinate columns, the engine is unknown, the timesteps are uneven, a
        position is not finite, or no atom has one of `types`.
    """
    if not os.path.exists(path):
        raise FileNotFoundError(f"trajectory: no such file {path}")
    if engine not in ("fast", "mdanalysis"):
        raise ValueError(f"engine must be 'fast' or 'mdanalysis', got {engine!r}")
    n_atoms, cols, triclinic = _dump_header(path)
    (cx, cy), scaled = _coord_cols(cols)
    if engine == "mdanalysis":
        return _read_dump_mda(path, cols, center=center, wheel_radius=wheel_radius, frame_dt=frame_dt,
                              diameter=diameter, sense=sense, types=types)
    if triclinic:
        raise ValueError("trajectory: triclinic dumps need engine='mdanalysis'")
    need = [c for c in ("id", "type", cx, cy, "diameter", "radius") if c in cols]
    parsed = _parse_dump_arrow(path, n_atoms, cols, need)
    if parsed is None:
        parsed = _parse_dump_pandas(path, n_atoms, cols, need)
    steps, lo, hi, at = parsed
    if "id" in cols:
        idc = at[:, :, need.index("id")]
        if not (np.all(idc == idc[:1]) and np.all(idc[0, 1:] > idc[0, :-1])):
            order = np.argsort(idc, axis=1, kind="stable")
            at = np.take_along_axis(at, order[:, :, None], axis=1)
    cols = need
    _check_steps(steps)
    x = at[:, :, cols.index(cx)]
    y = at[:, :, cols.index(cy)]
    if scaled:
        x = lo[:, 0:1] + x * (hi[:, 0:1] - lo[:, 0:1])
        y = lo[:, 1:2] + y * (hi[:, 1:2] - lo[:, 1:2])
    ids = at[0, :, cols.index("id")].astype(np.int64) if "id" in cols else np.arange(1, n_atoms + 1)
    types_all = at[0, :, cols.index("type")].astype(np.int64) if "type" in cols else np.ones(n_atoms, np.int64)
    sel = _type_mask(types_all, types)
    check_finite_positions(x[:, sel], y[:, sel], ids[sel], path, steps)
    diam = at[0, sel, cols.index("diameter")] if "diameter" in cols else (
        2 * at[0, sel, cols.index("radius")] if "radius" in cols else np.full(sel.sum(), np.nan))
    return _build(x[:, sel], y[:, sel], ids[sel], diam, None, center=center, wheel_radius=wheel_radius,
                  diameter=diameter, frame_dt=frame_dt, sense=sense,
                  meta=dict(source=os.path.abspath(path), format="dump", timesteps=steps.astype(np.int64).tolist()))


def _parse_dump_pandas(path, n_atoms, cols, need):
    """(steps, lo, hi, atoms) with atoms (frames, n_atoms, len(need)) float64, by pandas' C parser."""
    nc = len(cols)
    block = 5 + n_atoms
    df = pd.read_csv(path, sep=r"\s+", header=None, comment="I", names=range(nc), dtype=np.float64,
                     engine="c", skip_blank_lines=True)
    a = df.to_numpy()
    if a.shape[0] % block:
        raise ValueError(f"trajectory: {path}: number of atoms must stay {n_atoms} in every frame "
                         f"(got {a.shape[0]} data lines, not a multiple of {block})")
    a = a.reshape(-1, block, nc)
    return a[:, 0, 0], a[:, 2:5, 0], a[:, 2:5, 1], a[:, 5:, [cols.index(c) for c in need]]


def _parse_dump_arrow(path, n_atoms, cols, need):
    """Same as _parse_dump_pandas with pyarrow's multithreaded CSV reader on the atom lines only (a numerical kernel: one vectorised pass).

    Frames are located by their 'ITEM: TIMESTEP' headers (each header parsed: timestep, atom count,
    box); the atom sections are joined and parsed in one call, only the columns in `need`. Returns
    None (caller falls back to pandas) when pyarrow is missing or the text is not single-space
    separated.
    """
    try:
        import pyarrow as pa
        import pyarrow.csv as pacsv
    except ImportError:
        return None
    with open(path, "rb") as fh:
        raw = fh.read()
    key = b"ITEM: TIMESTEP"
    starts = []
    pos = raw.find(key)
    while pos >= 0:
        starts.append(pos)
        pos = raw.find(b"\n" + key, pos + 1)
        if pos >= 0:
            pos += 1
    n_fr = len(starts)
    if n_fr == 0:
        return None
    bounds = starts[1:] + [len(raw)]
    steps = np.empty(n_fr)
    box = np.empty((n_fr, 3, 2))
    pieces = []
    for k, (a, b) in enumerate(zip(starts, bounds)):
        h = raw.find(b"ITEM: ATOMS", a, b)
        e = raw.find(b"\n", h, b) if h >= 0 else -1
        if h < 0 or e < 0:
            end = " (the file ends inside it: truncated, or a run still writing)" if k == n_fr - 1 else ""
            raise ValueError(f"trajectory: {path}: frame {k} has no 'ITEM: ATOMS' section{end}")
        head = raw[a:h].split(b"\n")
        try:
            steps[k] = float(head[1])
            n_k = int(head[3])
            box[k] = [[float(v) for v in ln.split()[:2]] for ln in head[5:8]]
        except (IndexError, ValueError):
            raise ValueError(f"trajectory: {path}: frame {k} has a malformed header") from None
        if n_k != n_atoms:
            raise ValueError(f"trajectory: {path}: number of atoms must stay {n_atoms} in every frame "
                             f"(frame {k} has {n_k})")
        body = memoryview(raw)[e + 1:b]
        n_lines = raw.count(b"\n", e + 1, b) + (1 if b > e + 1 and raw[b - 1] != 10 else 0)
        if n_lines != n_atoms:
            end = " (the file ends inside it: truncated, or a run still writing)" if k == n_fr - 1 else ""
            raise ValueError(f"trajectory: {path}: frame {k} (timestep {int(steps[k])}) has {n_lines} atom lines, "
                             f"its header says {n_atoms}{end}")
        pieces.append(body)
        if len(body) and body[-1] != 10:
            pieces.append(b"\n")
    first = bytes(pieces[0][:200]).split(b"\n")[0]
    if b"\t" in first or b"  " in first or first.startswith(b" ") or b"\r" in first:
        return None
    names = list(cols) + (["_trail"] if first.endswith(b" ") else [])
    ints = [c for c in ("id", "type") if c in need]
    # bulk: id (as integers) and the coordinates; per-grain constants (type, diameter) from frame 0 only
    bulk = [c for c in need if c in ("id",) or c not in ("type", "diameter", "radius")]
    const = [c for c in need if c not in bulk]

    def parse(buf, inc):
        return pacsv.read_csv(pa.py_buffer(buf),
                              read_options=pacsv.ReadOptions(column_names=names, use_threads=True,
                                                             block_size=1 << 24),
                              parse_options=pacsv.ParseOptions(delimiter=" "),
                              convert_options=pacsv.ConvertOptions(
                                  include_columns=inc,
                                  column_types={c: (pa.int64() if c in ints else pa.float64()) for c in inc}))

    data = None
    try:
        tab0 = parse(pieces[0], const) if const else None
        data = b"".join(pieces)
        del raw, pieces
        tab = parse(data, bulk)
    except (pa.ArrowInvalid, pa.ArrowTypeError) as exc:
        import re

        val = re.search(r"invalid value '([^']*)'", str(exc))
        if val is None:
            return None  # not a number-conversion error: let the pandas parser try
        token = val.group(1).encode()
        row = 0
        if data is not None:  # the first atom line holding the bad token (whole field)
            at = re.search(rb"(?:^| )" + re.escape(token) + rb"(?: |$)", data, re.M)
            row = data.count(b"\n", 0, at.start()) if at else -1
        where = f"frame {row // n_atoms} (timestep {int(steps[row // n_atoms])}), atom line {row % n_atoms + 1}" \
            if row >= 0 else "some frame"
        raise ValueError(f"trajectory: {path}: {where}: not a number {val.group(1)!r} -- the file is corrupt") from None
    del data
    if tab.num_rows != n_fr * n_atoms:
        raise ValueError(f"trajectory: {path}: number of atoms must stay {n_atoms} in every frame "
                         f"(got {tab.num_rows} atom lines in {n_fr} frames)")
    at = np.empty((n_fr, n_atoms, len(need)))
    for j, c in enumerate(need):
        col = tab.column(c) if c in bulk else tab0.column(c)
        if col.null_count:
            return None
        if c in bulk:
            at[:, :, j] = np.asarray(col.to_numpy(), np.float64).reshape(n_fr, n_atoms)
        else:  # read from frame 0 only (the only frame read_dump takes them from); NaN elsewhere
            at[0, :, j] = col.to_numpy()
            at[1:, :, j] = np.nan
    return steps, box[:, :, 0], box[:, :, 1], at


def _check_steps(steps):
    if len(steps) > 2:
        d = np.diff(steps)
        if not np.all(d == d[0]) or d[0] <= 0:
            raise ValueError("trajectory: timesteps must increase in even increments (frame_dt applies "
                             f"to every frame); got increments {sorted(set(d.tolist()))[:5]}")


def _read_dump_mda(path, cols, *, center, wheel_radius, frame_dt, diameter, sense, types):
    import MDAnalysis as mda

    if not (("z" in cols) or ("zu" in cols) or ("zs" in cols) or ("zsu" in cols)):
        raise ValueError("trajectory: MDAnalysis's LAMMPSDUMP reader needs x, y and z columns; use engine='fast'")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(path, format="LAMMPSDUMP", topology_format="LAMMPSDUMP")
    reader = u.trajectory
    with open(path, "rb") as fh:  # the reader drops a frame the file ends inside without a word
        headers = fh.read().count(b"ITEM: TIMESTEP")
    if headers != len(reader):
        raise ValueError(f"trajectory: {path}: frame {len(reader)} is incomplete ({headers} frame headers, "
                         f"{len(reader)} complete frames): the file ends inside it (truncated, or a run still writing)")
    pos = reader.timeseries(order="fac").astype(np.float64)
    # undo the reader's subtraction of the box's lower corner, frame by frame
    lo = np.empty((len(reader), 3))
    steps = np.empty(len(reader))
    with open(path) as fh:
        for k, off in enumerate(reader._offsets):
            fh.seek(off)
            fh.readline()
            steps[k] = float(fh.readline())
            fh.readline(), fh.readline(), fh.readline()
            lo[k] = [float(fh.readline().split()[0]) for _ in range(3)]
    _check_steps(steps)
    pos += lo[:, None, :]
    ids = u.atoms.ids
    types_all = u.atoms.types
    sel = _type_mask(types_all, types)
    check_finite_positions(pos[:, sel, 0], pos[:, sel, 1], ids[sel], path, steps)
    return _build(pos[:, sel, 0], pos[:, sel, 1], ids[sel], np.full(sel.sum(), np.nan), None, center=center,
                  wheel_radius=wheel_radius, diameter=diameter, frame_dt=frame_dt, sense=sense,
                  meta=dict(source=os.path.abspath(path), format="dump", engine="mdanalysis"))
