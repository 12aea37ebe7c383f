"""Contact dumps of a run (§V): reading LAMMPS ``dump local`` files and placing each contact in the cell.

Units: lengths in mean diameters d, times in paper seconds, forces in the simulation's force unit, angles in
degrees from r-hat toward theta-hat (axial, in (-90, 90]). Input: ``dump local`` of ``compute pair/local dist dx
dy fx fy`` with ``property/local patom1 patom2`` (columns index id_i id_j dist dx dy fx fy); dx = x_i - x_j,
(fx, fy) the normal force on i due to j (positive along dx for a compressive contact). Dumps from production
decks since commit fe493f2 add ``p1 p2``, the tangential (frictional) force on i (columns ftx fty); older ones
have no tangential force, and it reads as 0 (ContactDump.meta["tangential"] says which). Grain-tooth contacts are
flagged ``wall``; a contact is ``strong`` when its normal force |f| exceeds its snapshot's mean over grain-grain
contacts.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from inputs.rundir import RunDir

from .angles import wrap180

ENTRY_COLUMNS = ["index", "id_i", "id_j", "dist", "dx", "dy", "fx", "fy"]
TANGENTIAL_COLUMNS = ["ftx", "fty"]  # the dump's optional last two columns (0 when it has none)
CONTACT_COLUMNS = ["block", "step", "t", "id_i", "id_j", "type_i", "type_j", "wall", "x", "y", "r", "theta",
                   "nx", "ny", "n_r", "n_t", "phi_deg", "f", "fn", "f_r", "f_t", "dist", "strong"]




@dataclass
class ContactDump:
    """The raw blocks of a contact dump: one row per touching pair per dump step.

    Parameters
    ----------
    entries : pandas.DataFrame
        ENTRY_COLUMNS and TANGENTIAL_COLUMNS (dist, dx, dy in the dump's length unit, or d once load_run_contacts has
        scaled them; fx, fy the normal and ftx, fty the tangential force on i in the simulation's force unit) plus
        block (0-based block number) and step (production timestep).
    steps : numpy.ndarray
        (n_blocks,) timesteps in file order.
    meta : dict
        Provenance (source: the file's absolute path; tangential: whether the file holds the tangential forces).
    """

    entries: pd.DataFrame
    steps: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def n_blocks(self) -> int:
        """Number of dump blocks (snapshots) in the file."""
        return len(self.steps)


def read_contacts(path: str) -> ContactDump:
    """Parse a LAMMPS ``dump local`` contact file (see the module docstring) into a ContactDump.

    One pandas C-parser pass over the whole file ("ITEM:" lines skipped as comments; the one-value lines are the
    step and entry count of each block, the two-value lines the box), so memory stays at the size of the table.

    Parameters
    ----------
    path : str
        The contact dump file.

    Returns
    -------
    ContactDump
        Its entries, lengths and forces as in the file.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        When the file is not a dump local with the 8 or 10 expected columns or a block's count does not match its
        entries.
    """
    if not os.path.exists(path):
        raise FileNotFoundError(f"contacts: no such file {path}")
    with open(path) as fh:
        head = [fh.readline() for _ in range(9)]
    if not head[0].startswith("ITEM: TIMESTEP") or not head[2].startswith("ITEM: NUMBER OF ENTRIES") \
            or not head[8].startswith("ITEM: ENTRIES"):
        raise ValueError(f"contacts: {path} is not a LAMMPS dump local (expected 'ITEM: TIMESTEP' ... "
                         "'ITEM: NUMBER OF ENTRIES' ... 'ITEM: ENTRIES')")
    ncol = len(head[8].split()) - 2
    names = ENTRY_COLUMNS + TANGENTIAL_COLUMNS
    if ncol not in (len(ENTRY_COLUMNS), len(names)):
        raise ValueError(f"contacts: {path} has {ncol} columns, expected {len(ENTRY_COLUMNS)} "
                         f"({' '.join(ENTRY_COLUMNS)}) or {len(names)} (with {' '.join(TANGENTIAL_COLUMNS)})")
    tangential = ncol == len(names)
    names = names if tangential else ENTRY_COLUMNS
    try:
        raw = pd.read_csv(path, sep=r"\s+", header=None, names=names, comment="I", engine="c",
                          skip_blank_lines=True, dtype=np.float64)
    except pd.errors.ParserError as err:  # a block wider than the first (e.g. a resume with other columns)
        raise ValueError(f"contacts: {path}: a block has more columns than the first one's {ncol} ({err})") from None
    ncols = raw.notna().sum(axis=1).to_numpy()
    single = np.nonzero(ncols == 1)[0]
    if single.size % 2:
        raise ValueError(f"contacts: {path}: truncated block header")
    steps = raw["index"].to_numpy()[single[0::2]].astype(np.int64)
    counts = raw["index"].to_numpy()[single[1::2]].astype(np.int64)
    is_entry = ncols == len(names)
    block = np.cumsum(np.isin(np.arange(len(raw)), single[0::2]))[is_entry] - 1
    df = raw[is_entry].reset_index(drop=True)
    found = np.bincount(block, minlength=len(steps)) if len(block) else np.zeros(len(steps), int)
    if len(df) + np.count_nonzero((ncols > 1) & ~is_entry) + single.size != len(raw) or np.any(found != counts):
        raise ValueError(f"contacts: {path}: entries per block {found.tolist()[:5]} do not match the headers "
                         f"{counts.tolist()[:5]} (or malformed lines)")
    for c in ("index", "id_i", "id_j"):
        df[c] = df[c].astype(np.int64)
    df.insert(0, "block", block.astype(np.int64))
    df.insert(1, "step", steps[block])
    if not tangential:
        df[TANGENTIAL_COLUMNS] = 0.0
    return ContactDump(entries=df, steps=steps, meta=dict(source=os.path.abspath(path), tangential=tangential))


# ----------------------------------------------------------------------------- geometry


def _atom_columns(atom_ids: np.ndarray, id_i: np.ndarray, id_j: np.ndarray):
    """Column indices into atom_ids of each contact's two atom ids; ValueError when one is not there."""
    order = np.argsort(atom_ids)
    pos_i = np.searchsorted(atom_ids[order], id_i)
    pos_j = np.searchsorted(atom_ids[order], id_j)
    if np.any(pos_i >= len(atom_ids)) or np.any(pos_j >= len(atom_ids)) \
            or np.any(atom_ids[order][np.minimum(pos_i, len(atom_ids) - 1)] != id_i) \
            or np.any(atom_ids[order][np.minimum(pos_j, len(atom_ids) - 1)] != id_j):
        raise ValueError("contacts: some contact ids are not in the topology's atom ids")
    return order[pos_i], order[pos_j]


def _block_mean(block: np.ndarray, f: np.ndarray, n_blocks: int) -> np.ndarray:
    """Mean of f per block (NaN for a block without samples)."""
    fsum = np.bincount(block, f, minlength=n_blocks)
    fcnt = np.bincount(block, minlength=n_blocks)
    with np.errstate(invalid="ignore", divide="ignore"):
        return fsum / fcnt


def contact_table(dump: ContactDump, x: np.ndarray, y: np.ndarray, atom_ids: np.ndarray, radius: np.ndarray,
                  types: np.ndarray, *, center=(0.0, 0.0), wheel_radius: float, sense: int = 1,
                  wall_types=(3, 4), times: np.ndarray | None = None) -> pd.DataFrame:
    """Every contact with its geometry in the cell's polar frame (CONTACT_COLUMNS).

    The contact point is x_i - a_i n with n = (dx, dy)/dist (from j to i). In the result: r is the contact point's
    distance from the wheel surface (d); theta its lab angle times sense (rad); nx, ny the lab-frame unit normal;
    n_r, n_t its components along r-hat and theta-hat (theta-hat along the wheel's motion); phi_deg the axial normal
    angle in degrees from r-hat toward theta-hat, in (-90, 90]; f = |(fx, fy)| and fn = f . n (> 0 compressive) in
    the simulation's force unit, f_r and f_t the whole force on i (normal and tangential) along r-hat and theta-hat
    at the contact point; dist the centre distance |x_i - x_j| (d; the branch vector is dist n); strong: f > the
    block's mean f over grain-grain contacts; t the block's time (s).

    Parameters
    ----------
    dump : ContactDump
        The contacts, dist, dx, dy in d.
    x, y : numpy.ndarray
        (n_blocks, n_atoms) positions of all atoms at each block's step, in d.
    atom_ids : numpy.ndarray
        (n_atoms,) atom ids, matching the columns of x, y.
    radius : numpy.ndarray
        (n_atoms,) radii in d.
    types : numpy.ndarray
        (n_atoms,) atom types.
    center : sequence of float
        The wheel centre (x, y) in d.
    wheel_radius : float
        R_i in d.
    sense : int
        +1 if the wheel turns counter-clockwise, -1 if clockwise.
    wall_types : sequence of int
        Atom types of the walls' teeth; a contact touching one is flagged wall.
    times : numpy.ndarray, optional
        (n_blocks,) block times in s (NaN when not given).

    Returns
    -------
    pandas.DataFrame
        One row per contact, columns CONTACT_COLUMNS.

    Raises
    ------
    ValueError
        When sense is not +-1, the position arrays do not match the blocks, or a contact id is not among atom_ids.
    """
    if sense not in (1, -1):
        raise ValueError(f"sense must be +1 (counter-clockwise) or -1 (clockwise), got {sense}")
    e = dump.entries
    x = np.atleast_2d(np.asarray(x, np.float64))
    y = np.atleast_2d(np.asarray(y, np.float64))
    if x.shape[0] != dump.n_blocks or x.shape != y.shape:
        raise ValueError(f"positions: need (n_blocks={dump.n_blocks}, n_atoms) arrays, got {x.shape}, {y.shape}")
    ai, aj = _atom_columns(np.asarray(atom_ids), e["id_i"].to_numpy(), e["id_j"].to_numpy())
    b = e["block"].to_numpy()
    dist = e["dist"].to_numpy(np.float64)
    nx, ny = e["dx"].to_numpy(np.float64) / dist, e["dy"].to_numpy(np.float64) / dist
    rad = np.asarray(radius, np.float64)
    cx = x[b, ai] - rad[ai] * nx - center[0]
    cy = y[b, ai] - rad[ai] * ny - center[1]
    alpha = np.arctan2(cy, cx)
    ca, sa = np.cos(alpha), np.sin(alpha)
    n_r = nx * ca + ny * sa
    n_t = sense * (-nx * sa + ny * ca)
    fx, fy = e["fx"].to_numpy(np.float64), e["fy"].to_numpy(np.float64)
    f = np.hypot(fx, fy)
    tx, ty = (e[c].to_numpy(np.float64) if c in e else 0.0 for c in TANGENTIAL_COLUMNS)
    gx, gy = fx + tx, fy + ty  # normal + tangential
    types = np.asarray(types).astype(np.int64)
    ti, tj = types[ai], types[aj]
    wall = np.isin(ti, wall_types) | np.isin(tj, wall_types)
    nb = dump.n_blocks
    fmean = _block_mean(b[~wall], f[~wall], nb)
    t = np.full(nb, np.nan) if times is None else np.asarray(times, np.float64)
    return pd.DataFrame(dict(
        block=b, step=e["step"].to_numpy(), t=t[b], id_i=e["id_i"].to_numpy(), id_j=e["id_j"].to_numpy(),
        type_i=ti, type_j=tj, wall=wall, x=cx + center[0], y=cy + center[1], r=np.hypot(cx, cy) - wheel_radius,
        theta=sense * alpha, nx=nx, ny=ny, n_r=n_r, n_t=n_t, phi_deg=wrap180(np.degrees(np.arctan2(n_t, n_r))), f=f,
        fn=fx * nx + fy * ny, f_r=gx * ca + gy * sa, f_t=sense * (-gx * sa + gy * ca), dist=dist, strong=f > fmean[b]))


@dataclass
class RunContacts:
    """A run's contacts with geometry and the atoms' state at each block.

    Parameters
    ----------
    table : pandas.DataFrame
        The contacts, CONTACT_COLUMNS (see contact_table).
    x, y : numpy.ndarray
        (n_blocks, n_atoms) positions in d.
    ids : numpy.ndarray
        (n_atoms,) atom ids.
    radius : numpy.ndarray
        (n_atoms,) radii in d.
    types : numpy.ndarray
        (n_atoms,) atom types.
    times : numpy.ndarray
        (n_blocks,) block times in s.
    center : tuple
        The wheel centre (x, y) in d.
    wheel_radius : float
        R_i in d.
    sense : int
        +1 if the wheel turns counter-clockwise, -1 if clockwise.
    wall_types : tuple
        Atom types of the walls' teeth.
    flow_types : tuple
        Atom types of the flowing grains.
    meta : dict
        Provenance: config, contacts file, frames, tangential (whether the dump holds the tangential forces).
    """

    table: pd.DataFrame
    x: np.ndarray
    y: np.ndarray
    ids: np.ndarray
    radius: np.ndarray
    types: np.ndarray
    times: np.ndarray
    center: tuple
    wheel_radius: float
    sense: int
    wall_types: tuple
    flow_types: tuple
    meta: dict = field(default_factory=dict)


def load_config(path: str) -> dict:
    """A run.yaml as a dict, with trajectory, topology and contacts paths made absolute.

    Parameters
    ----------
    path : str
        The run.yaml file.

    Returns
    -------
    dict
        The run's configuration; contacts defaults to contacts.dump beside the file.
    """
    from .io import load_run_config

    cfg = load_run_config(path)
    cfg.setdefault("contacts", str(RunDir(os.path.dirname(os.path.abspath(path))).contacts))
    return cfg


def resolve_run(path: str, config: str | None = None) -> dict:
    """Configuration of a run directory or of a contacts file, from the run.yaml next to it unless `config` is given.

    Parameters
    ----------
    path : str
        A run directory, or a contact dump file.
    config : str, optional
        A run.yaml to use instead.

    Returns
    -------
    dict
        The run's configuration (center, wheel_radius, diameter in the trajectory's length unit; frame_dt in s;
        frame_every in timesteps; trajectory, topology and contacts paths).

    Raises
    ------
    ValueError
        When run.yaml lacks a key needed to place contacts in the cell.
    """
    if os.path.isdir(path):
        cfg = load_config(config or str(RunDir(path).run_file))
        cfg["contacts"] = str(RunDir(path).contacts) if config is None else cfg["contacts"]
    else:
        cfg = load_config(config or str(RunDir(os.path.dirname(os.path.abspath(path))).run_file))
        cfg["contacts"] = os.path.abspath(path)
    for k in ("center", "wheel_radius", "frame_dt", "frame_every", "trajectory", "topology"):
        if cfg.get(k) is None:
            raise ValueError(f"config: run.yaml lacks `{k}` (needed to place contacts in the cell)")
    return cfg


def load_run_contacts(path: str, config: str | None = None) -> RunContacts:
    """Read a run's contact dump and the matching DCD frames into a RunContacts (lengths in d, times in s).

    Block step s is DCD frame s / frame_every.

    Parameters
    ----------
    path : str
        A run directory (contacts.dump, run.yaml, traj.dcd, system.data) or a contacts file.
    config : str, optional
        The run.yaml to use instead of the one next to path.

    Returns
    -------
    RunContacts
        The contacts with geometry (forces in the simulation's force unit) and the atoms at each block.

    Raises
    ------
    ValueError
        When a contact step is not a multiple of frame_every or its frame is not in the trajectory.
    """
    import warnings

    import MDAnalysis as mda

    from .io import read_data_atoms

    cfg = resolve_run(path, config)
    dump = read_contacts(cfg["contacts"])
    d = float(cfg.get("diameter", 1.0))
    fe = int(cfg["frame_every"])
    if np.any(dump.steps % fe):
        raise ValueError(f"frame_every: contact steps {dump.steps[dump.steps % fe != 0][:3]} are not multiples of "
                         f"frame_every={fe}")
    frames = dump.steps // fe
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(cfg["topology"], cfg["trajectory"], format="DCD", topology_format="DATA",
                         atom_style="id type diameter density x y z")
    nfr = len(u.trajectory)
    if frames.max() >= nfr:
        raise ValueError(f"frame_every: contact step {dump.steps.max()} is frame {frames.max()}, "
                         f"but the trajectory has frames 0..{nfr - 1}")
    pos = np.stack([ts.positions.astype(np.float64) for ts in u.trajectory[list(frames)]])  # blocks x atoms x 3
    atoms = read_data_atoms(cfg["topology"]).set_index("id")
    ids = u.atoms.ids
    diam = atoms["diameter"].reindex(ids).to_numpy(np.float64) / d
    types = atoms["type"].reindex(ids).to_numpy()
    center = (cfg["center"][0] / d, cfg["center"][1] / d)
    times = frames * float(cfg["frame_dt"])
    wall_types = tuple(int(t) for t in cfg.get("wall_types", (3, 4)))
    sense = int(cfg.get("sense", 1))
    dump.entries["dist"] /= d
    dump.entries["dx"] /= d
    dump.entries["dy"] /= d
    tab = contact_table(dump, pos[:, :, 0] / d, pos[:, :, 1] / d, ids, 0.5 * diam, types, center=center,
                        wheel_radius=float(cfg["wheel_radius"]) / d, sense=sense, wall_types=wall_types,
                        times=times)
    return RunContacts(table=tab, x=pos[:, :, 0] / d, y=pos[:, :, 1] / d, ids=ids, radius=0.5 * diam, types=types,
                       times=times, center=center, wheel_radius=float(cfg["wheel_radius"]) / d, sense=sense,
                       wall_types=wall_types, flow_types=tuple(int(t) for t in cfg.get("flow_types", (1, 2))),
                       meta=dict(config=cfg, contacts=cfg["contacts"], frames=frames.tolist(),
                                 tangential=dump.meta["tangential"]))


