"""One row of the report's numbers table, and the notes rows share (postproc.report.numbers)."""
from __future__ import annotations

import numpy as np

NUMBERS_COLUMNS = ["quantity", "paper_value", "simulated_value", "ci_lo", "ci_hi", "units", "where", "note"]

DIFFUSIVE_BAND = ("mean over bins from r = 3 d out to the first whose MSD exponent over the fit window is < 0.8 "
                  "(tables.diffusive_band; beyond it the grains are caged, as the paper's unresolved far field); "
                  "NaN: the bin at 3 d is caged already")
DIFFUSIVE_NOTE = DIFFUSIVE_BAND + ("; CI from the bootstrap's joint resamples of the bins (report.bin_means; from the "
                                  "per-bin CIs as independent when the analysis has no diffusivity_boot.csv)")


def row(quantity, paper, sim=np.nan, lo=np.nan, hi=np.nan, units="", where="", note="") -> dict:
    """One numbers-table row (NUMBERS_COLUMNS): the paper's value beside the simulated one and its CI.

    Parameters
    ----------
    quantity : str
        What the row measures.
    paper : str
        The paper's value as the paper states it (postproc.paper.text).
    sim, lo, hi : float or str
        The simulated value and its 95% interval (NaN: not measured), in `units`.
    units, where, note : str
        The units; the figure and table the value comes from; how it was measured.

    Returns
    -------
    dict
        The row, keyed by NUMBERS_COLUMNS.
    """
    return dict(quantity=quantity, paper_value=paper, simulated_value=sim, ci_lo=lo, ci_hi=hi, units=units,
                where=where, note=note)
