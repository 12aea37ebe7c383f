"""The cross-engine figure: one run's (or seed ensemble's) v_θ(r), D_rr(r), D_θθ(r) per engine and z per r bin.

Input: a postproc.bin_comparison.compare table (r in d, v in d/s, D in d²/s, errors 1σ); matplotlib is imported
when the figure is drawn.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..run_bins import QUANTITIES
from ..run_scenes import ENGINE_LABELS, ENGINES


def engines_side_by_side(table: pd.DataFrame, names=ENGINES, title: str | None = None):
    """Both engines' v_theta(r), D_rr(r), D_tt(r) with 1-sigma error bars, and z per r bin with the 1, 2 sigma bands.

    The top row has a log y axis when every value is positive.

    Parameters
    ----------
    table : pandas.DataFrame
        A postproc.bin_comparison.compare table: r_lo, r_hi (d), q_<name>, q_err_<name> (v in d/s, D in d^2/s) and
        q_z per quantity.
    names : sequence of two str
        The two engines' column suffixes (default "lammps", "liggghts").
    title : str, optional
        The figure's title (default: the engines' names and how z is defined).

    Returns
    -------
    matplotlib.figure.Figure
        A 2 x 3 figure.
    """
    import matplotlib.pyplot as plt

    na, nb = names
    colors = {na: "tab:blue", nb: "tab:orange"}
    fig, ax = plt.subplots(2, 3, figsize=(13.5, 6.6), sharex=True, layout="constrained",
                           gridspec_kw={"height_ratios": [2.2, 1.0]})
    fig._couette_tight = False
    r = 0.5 * (table["r_lo"].to_numpy(float) + table["r_hi"].to_numpy(float))
    w = float(np.median(table["r_hi"] - table["r_lo"])) if len(table) else 1.0
    for j, (q, (label, units, _)) in enumerate(QUANTITIES.items()):
        top, bot = ax[0, j], ax[1, j]
        positive = True
        for k, n in enumerate((na, nb)):
            y, e = table[f"{q}_{n}"].to_numpy(float), table[f"{q}_err_{n}"].to_numpy(float)
            ok = np.isfinite(y)
            positive &= bool(np.all(y[ok] > 0))
            top.errorbar(r[ok] + (k - 0.5) * 0.12 * w, y[ok], yerr=np.nan_to_num(e[ok]), fmt="o-", ms=4, lw=1.2,
                         capsize=2.5, color=colors[n], label=ENGINE_LABELS.get(n, n))
        if positive:
            top.set_yscale("log")
        top.set_title(f"{label}(r)")
        top.set_ylabel(f"{label} ({units})")
        top.legend(loc="upper right")
        z = table[f"{q}_z"].to_numpy(float)
        ok = np.isfinite(z)
        bot.axhspan(-2, 2, color="0.9", zorder=0)
        bot.axhspan(-1, 1, color="0.78", zorder=0)
        bot.axhline(0, color="0.3", lw=0.8)
        bot.bar(r[ok], z[ok], width=0.6 * w, zorder=2,
                color=["tab:green" if abs(v) <= 1 else "gold" if abs(v) <= 2 else "tab:red" for v in z[ok]])
        zmax = max(3.0, float(np.abs(z[ok]).max()) * 1.15) if ok.any() else 3.0
        bot.set_ylim(-zmax, zmax)
        bot.set_ylabel("z (σ)")
        bot.set_xlabel("r = R − R_i (d)")
        n_ok = int(ok.sum())
        bot.set_title(f"z per bin: {int((np.abs(z[ok]) <= 2).sum())}/{n_ok} within 2σ"
                      + (f", max |z| = {np.abs(z[ok]).max():.2f}" if n_ok else ""), fontsize=9.5)
    fig.suptitle(title or f"{ENGINE_LABELS.get(na, na)} vs {ENGINE_LABELS.get(nb, nb)}: error bars 1σ; "
                 f"z = ({ENGINE_LABELS.get(nb, nb)} − {ENGINE_LABELS.get(na, na)}) / √(σ_a² + σ_b²), "
                 "grey bands |z| ≤ 1, 2", fontsize=11.5)
    return fig
