"""Diffusivity fields D_rr(r), D_tt(r), D_rt(r) from a measured table (diffusivity.csv of `couette analyze`).

Linear interpolation between bin mid-points, held constant beyond the ends; used to drive the walk or the moment
solver with measured diffusivities (postproc.models.fields.Fields.with_diffusivity).

Units: r in mean grain diameters d from the wheel surface, diffusivities in d^2/s on the paper's clock.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


def table_diffusivity(r_lo, r_hi, D_rr, D_tt, D_rt=None):
    """D(r) callables from a measured diffusivity table.

    Linear interpolation between bin mid-points (numpy.interp), held constant beyond the ends; negative values are
    clipped at 0 for D_rr, D_tt.

    Parameters
    ----------
    r_lo, r_hi : array_like
        Bin edges, in d.
    D_rr, D_tt : array_like
        Diffusivities per bin, in d^2/s.
    D_rt : array_like, optional
        Cross term per bin, in d^2/s.

    Returns
    -------
    tuple
        Interpolating callables D_rr(r), D_tt(r) and D_rt(r) (None without D_rt): r in d, D in d^2/s.

    Raises
    ------
    ValueError
        When a component has no finite value.
    """
    mid = 0.5 * (np.asarray(r_lo, float) + np.asarray(r_hi, float))
    order = np.argsort(mid)
    mid = mid[order]

    def make(vals, clip):
        vals = np.asarray(vals, float)[order]
        ok = np.isfinite(vals)
        if ok.sum() < 1:
            raise ValueError("diffusivity table has no finite values")
        m, y = mid[ok], vals[ok]
        y = np.clip(y, 0, None) if clip else y
        return lambda r: np.interp(np.asarray(r, float), m, y)

    return make(D_rr, True), make(D_tt, True), (None if D_rt is None else make(D_rt, False))


def read_diffusivity_csv(path):
    """Read diffusivity.csv into D callables (see table_diffusivity).

    Parameters
    ----------
    path : str or Path
        A diffusivity.csv with r_lo, r_hi (d), D_rr, D_tt and optionally D_rt (d^2/s).

    Returns
    -------
    tuple
        The callables of table_diffusivity (r in d, D in d^2/s; D_rt None when the file has none).

    Raises
    ------
    ValueError
        When the file lacks r_lo, r_hi, D_rr or D_tt.
    """
    df = pd.read_csv(Path(path))
    for col in ("r_lo", "r_hi", "D_rr", "D_tt"):
        if col not in df:
            raise ValueError(f"diffusivity table {path} lacks column {col!r} (needs r_lo, r_hi, D_rr, D_tt)")
    return table_diffusivity(df["r_lo"], df["r_hi"], df["D_rr"], df["D_tt"],
                             df["D_rt"] if "D_rt" in df else None)
