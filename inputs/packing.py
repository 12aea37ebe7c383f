"""The prepared packing, checked before it is sheared: area fraction, overlaps, contacts per grain.

Read from LAMMPS's write_data file (atom_style sphere: id type diameter density x y z ...),
lengths in d. Overlaps are (d_i + d_j)/2 - |x_i - x_j| for touching pairs, wall-wall pairs excluded.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from .liggghts import LENGTH_UNIT_CM
from .runner.errors import CheckFailed
from .scene import FLOW_TYPES, Scene

# beyond these the packing is compressed far above jamming (measured on tiny: mean 2.2% of d at area
# fraction 0.82, 3.6% at 0.86, 4.9% at 0.90; max 8%, 12%, 14%)
MAX_MEAN_OVERLAP = 0.04  # d
MAX_OVERLAP = 0.20  # d


def read_sphere_atoms(path: str | Path) -> dict:
    """ids, types, diameters, x, y from a write_data file (atom_style sphere), sorted by id (postproc.io's reader).

    Parameters
    ----------
    path : str or Path
        A write_data file of either engine, e.g. system.data.

    Returns
    -------
    dict of str to numpy.ndarray
        id, type, diameter, x, y per atom; lengths in the file's unit (d for LAMMPS, cm for LIGGGHTS).
    """
    from postproc.io import read_data_atoms

    return {k: v.to_numpy() for k, v in read_data_atoms(str(path)).items()}


def packing_report(scene: Scene, data_file: str | Path) -> dict:
    """Area fraction of the flowing grains in the annulus, overlap statistics and contacts per grain.

    A LIGGGHTS system.data is in cm (inputs.liggghts.LENGTH_UNIT_CM per d): its lengths are converted to d first, so
    the report is in d on both engines.

    Parameters
    ----------
    scene : Scene
        The run's scene (its annulus_area, d^2).
    data_file : str or Path
        The prepared packing (system.data, atom_style sphere).

    Returns
    -------
    dict
        n_flow (flowing grains), area_fraction (dimensionless), overlap_mean (over touching pairs) and
        overlap_max (d), contacts_per_grain (touching pairs with a flowing grain x 2 / n_flow).
    """
    atoms = read_sphere_atoms(data_file)
    per_d = LENGTH_UNIT_CM if scene.config["run"]["engine"] == "liggghts" else 1.0  # file length unit per d
    d, t = atoms["diameter"] / per_d, atoms["type"]
    xy = np.column_stack([atoms["x"], atoms["y"]]) / per_d
    flow = np.isin(t, FLOW_TYPES)
    pairs = cKDTree(xy).query_pairs(float(d.max()), output_type="ndarray")
    pairs = pairs[flow[pairs[:, 0]] | flow[pairs[:, 1]]]
    overlap = 0.5 * (d[pairs[:, 0]] + d[pairs[:, 1]]) - np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1)
    touching = overlap > 0
    return {
        "n_flow": int(flow.sum()),
        "area_fraction": float(np.sum(np.pi / 4 * d[flow] ** 2) / scene.annulus_area),
        "overlap_mean": float(overlap[touching].mean()) if touching.any() else 0.0,
        "overlap_max": float(overlap.max()) if len(overlap) else 0.0,
        "contacts_per_grain": float(2 * touching.sum() / max(flow.sum(), 1)),
    }


def check_packing(report: dict) -> None:
    """Fail on a packing compressed far above jamming, before it is sheared.

    Parameters
    ----------
    report : dict
        packing_report's result (overlaps in d).

    Raises
    ------
    CheckFailed
        Mean overlap above MAX_MEAN_OVERLAP or largest above MAX_OVERLAP (d).
    """
    if report["overlap_mean"] > MAX_MEAN_OVERLAP or report["overlap_max"] > MAX_OVERLAP:
        raise CheckFailed(
            f"prepared packing overlaps by {report['overlap_mean']:.3f} d on average, up to {report['overlap_max']:.3f} d "
            f"(bounds {MAX_MEAN_OVERLAP} and {MAX_OVERLAP} d) at area fraction {report['area_fraction']:.3f}: "
            f"far above jamming; lower grains.area_fraction")
