"""Fidelity to the experiment: the headline numbers of runs, pooled over seeds per setting, beside the paper.

A *setting* is one scene (a preset plus overrides) run with several seeds. Each run contributes one value
per headline quantity (read from its report's numbers.csv, see :func:`postproc.fidelity_runs.run_headlines`).
This module turns a tidy table of such values into

- per (setting, quantity): the mean over seeds, the error of that mean and a verdict against the paper
  (:func:`summarise`), and
- per convergence leg (a setting that varies one thing from a base setting): the change of each mean and a
  verdict, converged or drifting (:func:`convergence`).

Verdicts against the paper:

- ``relative`` quantities agree when |mean - paper| <= tolerance * |paper|, are *outside* when even the
  mean's 2-sigma interval stays beyond that, and are *undecided* otherwise;
- ``angle`` quantities (degrees) compare with a range [lo, hi]: the distance from the range, with the same
  three verdicts against an absolute tolerance in degrees;
- ``sign`` quantities agree when the 2-sigma interval lies on the paper's side of zero, are outside when it lies
  on the other side, undecided when it straddles zero.

Errors: a setting's error is the error of its mean over seeds, floored at the seed scatter pooled over the
settings of its scatter group (by default all; e.g. those of one geometry) with two or more seeds
(:func:`seed_scatter`: s_pooled^2 = sum (n_i - 1) s_i^2 / sum (n_i - 1)), as s_pooled / sqrt(n). A run's own
error (its CI) counts its time noise (the chain angle's also its bins' spread), and one packing differs from
another by more than that (benchmarks/results/fidelity_seed_scatter.csv: sd against the runs' median own error), so a
one-seed setting's error is the pooled scatter, and a two-seed setting's scatter (one degree of freedom) is not
trusted below it. Column error_from says which: "seeds", "pooled seed scatter" or "run" (no setting of the group has two
seeds).

Convergence: a leg's change is within noise (*converged*) when |change| <= 2 sigma of the change, sigma the
errors of both means in quadrature; otherwise *drifts*.

Units: as in the report (1/d for decay rates, d^2 for D/gamma-dot, degrees for angles).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import paper

Z2 = 2.0  # the "2 sigma" of every verdict here


@dataclass(frozen=True)
class Headline:
    """One headline quantity: its key, the report's numbers.csv row, the paper's value and how to compare.

    Parameters
    ----------
    key : str
        Short name (the quantity of the per-run table and of fidelity.csv).
    label : str
        The `quantity` of the report's numbers.csv row it is read from.
    paper : float
        The paper's value in the report's units (1/d, d^2, degrees; for angles the middle of the range).
    kind : str
        "relative", "angle" or "sign": how a mean is compared with the paper (module docstring).
    tolerance : float
        Allowed deviation: a fraction of the paper's value (relative) or degrees beyond the range (angle); unused
        for sign.
    role : str
        "calibration" (tuned on) or "validation" (never tuned on).
    paper_text : str
        The paper's value as the report prints it, with units and figure.
    paper_range : tuple of float, optional
        (lo, hi) of the paper's range in degrees, for angle quantities.
    """

    key: str
    label: str            # the `quantity` of the report's numbers.csv row
    paper: float          # the paper's value (for angles: the middle of the range)
    kind: str             # "relative" | "angle" | "sign"
    tolerance: float      # relative (fraction), angle (degrees); unused for sign
    role: str             # "calibration" (tuned on) | "validation" (never tuned on)
    paper_text: str
    paper_range: tuple[float, float] | None = None


HEADLINES = (
    Headline("vtheta_decay", "exponential fit decay rate", paper.value("exp_b"), "relative", 0.10, "calibration",
             f"{paper.text('exp_b')} /d (Fig. 2, r < 7.5 d)"),
    Headline("vtheta_tail", "v_θ tail decay rate (several frame rates)", paper.value("tail_b"), "relative", 0.10,
             "calibration", f"{paper.text('tail_b')} /d (Fig. 3)"),
    Headline("D_rr_over_rate", "D_rr/γ̇ (one run, f = 1 mHz)", paper.value("k_rr_1mHz"), "relative", 0.25,
             "validation", f"{paper.text('k_rr_1mHz')} d² (Fig. 8)"),
    Headline("D_tt_over_rate", "D_θθ/γ̇ (one run, f = 1 mHz)", paper.value("k_tt_1mHz"), "relative", 0.25,
             "validation", f"{paper.text('k_tt_1mHz')} d² at 1 mHz ({paper.text('k_tt_all')} over three rates; Figs. 8, 9)"),
    Headline("D_rr_binmean", "D_rr/γ̇, mean over bins 2 ≤ r < 7.5 d", paper.value("k_rr_1mHz"), "relative", 0.25,
             "validation", f"{paper.text('k_rr_1mHz')} d² (Figs. 8, 9B: a constant D/γ̇ over the bins)"),
    Headline("D_tt_binmean", "D_θθ/γ̇, mean over bins 2 ≤ r < 7.5 d", paper.value("k_tt_1mHz"), "relative", 0.25,
             "validation", f"{paper.text('k_tt_1mHz')} d² at 1 mHz (Figs. 8, 9B: a constant D/γ̇ over the bins)"),
    Headline("D_ratio", "D_θθ/D_rr", paper.value("D_ratio"), "relative", 0.20, "validation",
             f"{paper.text('D_ratio')} (Fig. 9)"),
    Headline("D_rt_far", "D_rθ away from the wheel (diffusive bins r ≥ 3 d, MSD)", -1.0, "sign", 0.0, "validation",
             f"{paper.text('D_rt_sign')} away from the wheel (Fig. 10)"),
    Headline("phi_min_far", "φ_min away from the wheel (mean over the diffusive bins r ≥ 3 d)", float(np.mean(paper.value("phi_min_far"))),
             "angle", 5.0, "validation", f"{paper.text('phi_min_far')}° (Figs. 15, 16)",
             tuple(paper.value("phi_min_far"))),
    Headline("chain_angle", "force-chain angle pooled over r ≥ 2 d", float(np.mean(paper.value("chain_angle"))),
             "angle", 5.0, "validation", f"{paper.text('chain_angle')}° from r̂ (Fig. 13)",
             tuple(paper.value("chain_angle"))),
)
BY_KEY = {h.key: h for h in HEADLINES}
RUN_COLUMNS = ("setting", "seed", "quantity", "value", "se")
FIDELITY_COLUMNS = ("quantity", "paper", "setting", "mean", "error", "n_seeds", "I_wheel", "verdict", "role",
                    "seed_sd", "error_from")


def paper_verdict(h: Headline, mean: float, error: float) -> str:
    """The verdict of one setting's mean against the paper: agrees, outside, undecided or not measured.

    Parameters
    ----------
    h : Headline
        The quantity and how to compare it.
    mean : float
        The setting's mean over seeds, in the headline's units.
    error : float
        Its 1-sigma error, same units (NaN counts as 0).

    Returns
    -------
    str
        "agrees", "outside", "undecided" or "not measured" (mean not finite).
    """
    if not np.isfinite(mean):
        return "not measured"
    err = error if np.isfinite(error) else 0.0
    if h.kind == "sign":
        lo, hi = mean - Z2 * err, mean + Z2 * err
        if np.sign(h.paper) * lo > 0 and np.sign(h.paper) * hi > 0:
            return "agrees"
        if np.sign(h.paper) * lo < 0 and np.sign(h.paper) * hi < 0:
            return "outside"
        return "undecided"
    if h.kind == "angle":
        lo_r, hi_r = h.paper_range
        distance = max(lo_r - mean, 0.0, mean - hi_r)
        allowed = h.tolerance
    else:
        distance = abs(mean - h.paper)
        allowed = h.tolerance * abs(h.paper)
    if distance <= allowed:
        return "agrees"
    if distance - Z2 * err > allowed:
        return "outside"
    return "undecided"


def scatter_group(setting: str, groups: dict[str, str] | None = None) -> str:
    """The scatter group of a setting (seed_scatter's and summarise's rule).

    Parameters
    ----------
    setting : str
        A setting's name.
    groups : dict, optional
        {setting: scatter group}.

    Returns
    -------
    str
        groups[setting]; the setting itself when it is not in groups; "all" when groups is None.
    """
    return "all" if groups is None else groups.get(setting, setting)


def seed_scatter(runs: pd.DataFrame, groups: dict[str, str] | None = None) -> pd.DataFrame:
    """Per scatter group and quantity: the seed-to-seed standard deviation pooled over the group's settings.

    Only settings with two or more seeds contribute.

    Parameters
    ----------
    runs : pandas.DataFrame
        The per-run table (RUN_COLUMNS); NaN values are left out.
    groups : dict, optional
        {setting: scatter group}; a setting not in it is a group of its own. None: one group, "all".

    Returns
    -------
    pandas.DataFrame
        Indexed by (group, quantity): sd (sqrt(sum (n_i - 1) s_i^2 / sum (n_i - 1)), s_i a setting's sample
        standard deviation over its n_i seeds; headline units) and dof (sum (n_i - 1)). Pairs without a setting of
        two seeds are absent.
    """
    ok = runs.dropna(subset=["value"])
    group = ok["setting"].map(lambda st: scatter_group(st, groups)).rename("group")
    g = ok.groupby([group, ok["quantity"], ok["setting"]])["value"]
    per = pd.DataFrame({"n": g.size(), "var": g.var(ddof=1)})
    per = per[per["n"] >= 2]
    per["ss"] = (per["n"] - 1) * per["var"]
    out = per.groupby(level=["group", "quantity"]).agg(ss=("ss", "sum"), dof=("n", lambda n: int((n - 1).sum())))
    return pd.DataFrame({"sd": np.sqrt(out["ss"] / out["dof"]), "dof": out["dof"]})


def _pool(values: np.ndarray, ses: np.ndarray, seed_sd: float = np.nan) -> tuple[float, float, str]:
    """Mean over seeds, its error and where the error comes from: the seeds' scatter (n >= 2) or the run's own
    error (n = 1), either floored at seed_sd / sqrt(n) (the pooled seed scatter; NaN: no floor)."""
    ok = np.isfinite(values)
    v, s = values[ok], ses[ok]
    if v.size == 0:
        return np.nan, np.nan, ""
    if v.size == 1:
        own, source = (float(s[0]) if np.isfinite(s[0]) else np.nan), "run"
    else:
        own, source = float(v.std(ddof=1) / np.sqrt(v.size)), "seeds"
    floor = seed_sd / np.sqrt(v.size)
    if np.isfinite(floor) and not own >= floor:  # a NaN own error takes the floor too
        return float(v.mean()), float(floor), "pooled seed scatter"
    return float(v.mean()), own, source


def summarise(runs: pd.DataFrame, diagnostics: pd.DataFrame | None = None,
              groups: dict[str, str] | None = None) -> pd.DataFrame:
    """fidelity.csv's rows from a tidy per-run table: mean over seeds, its error and the verdict per setting.

    Parameters
    ----------
    runs : pandas.DataFrame
        Columns setting, seed, quantity (a Headline key), value, se (the run's own 1-sigma error, NaN if unknown),
        values in the headline's units.
    diagnostics : pandas.DataFrame, optional
        Columns setting, seed, I_wheel (inertial number at the wheel, dimensionless), averaged per setting.
    groups : dict, optional
        {setting: scatter group} for the error floor (seed_scatter); None: one group of every setting.

    Returns
    -------
    pandas.DataFrame
        FIDELITY_COLUMNS, one row per (setting, headline quantity) present in `runs`: error is the 1-sigma error of
        the mean (module docstring, Errors), seed_sd the pooled seed scatter it is floored at (NaN: none).

    Raises
    ------
    ValueError
        When `runs` lacks a column or names an unknown quantity.
    """
    missing = set(RUN_COLUMNS) - set(runs.columns)
    if missing:
        raise ValueError(f"run table: missing columns {sorted(missing)} (need {', '.join(RUN_COLUMNS)})")
    unknown = set(runs["quantity"]) - set(BY_KEY)
    if unknown:
        raise ValueError(f"run table: unknown quantities {sorted(unknown)}; known: {', '.join(BY_KEY)}")
    i_wheel = {}
    if diagnostics is not None and len(diagnostics):
        i_wheel = diagnostics.groupby("setting")["I_wheel"].mean().to_dict()
    scatter = seed_scatter(runs, groups)["sd"].to_dict()
    rows = []
    for (setting, key), g in runs.groupby(["setting", "quantity"], sort=False):
        h = BY_KEY[key]
        sd = scatter.get((scatter_group(setting, groups), key), np.nan)
        mean, err, source = _pool(g["value"].to_numpy(float), g["se"].to_numpy(float), sd)
        rows.append(dict(quantity=key, paper=h.paper, setting=setting, mean=mean, error=err,
                         n_seeds=int(np.isfinite(g["value"].to_numpy(float)).sum()),
                         I_wheel=i_wheel.get(setting, np.nan), verdict=paper_verdict(h, mean, err), role=h.role,
                         seed_sd=sd, error_from=source))
    return pd.DataFrame(rows, columns=list(FIDELITY_COLUMNS))


def convergence(summary: pd.DataFrame, legs: dict[str, tuple[str, str]]) -> pd.DataFrame:
    """Per leg and quantity: the change of the mean from the base setting and whether it is within noise (2 sigma).

    Parameters
    ----------
    summary : pandas.DataFrame
        The table of `summarise`.
    legs : dict
        {leg name: (base setting, varied setting)}.

    Returns
    -------
    pandas.DataFrame
        Columns leg, quantity, base, setting, change, change_err (headline units), relative_change (fraction of the
        base mean), n_seeds_base, n_seeds, verdict ("converged", "drifts" or "not measured").
    """
    rows = []
    idx = summary.set_index(["setting", "quantity"])
    for leg, (base, varied) in legs.items():
        for key in summary.loc[summary["setting"] == varied, "quantity"]:
            if (base, key) not in idx.index:
                continue
            b, v = idx.loc[(base, key)], idx.loc[(varied, key)]
            change = v["mean"] - b["mean"]
            err = float(np.hypot(b["error"], v["error"]))
            if not np.isfinite(change):
                verdict = "not measured"
            else:
                verdict = "converged" if abs(change) <= Z2 * (err if np.isfinite(err) else 0.0) else "drifts"
            rows.append(dict(leg=leg, quantity=key, base=base, setting=varied, change=change, change_err=err,
                             relative_change=change / b["mean"] if b["mean"] else np.nan,
                             n_seeds_base=int(b["n_seeds"]), n_seeds=int(v["n_seeds"]), verdict=verdict))
    return pd.DataFrame(rows, columns=["leg", "quantity", "base", "setting", "change", "change_err",
                                       "relative_change", "n_seeds_base", "n_seeds", "verdict"])


def read_table(path) -> pd.DataFrame:
    """A fidelity CSV written by benchmarks/fidelity.py (its first line, a '#' comment, names the commit).

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    pandas.DataFrame
        Its rows (FIDELITY_COLUMNS, or the convergence table's columns).
    """
    return pd.read_csv(path, comment="#")


def _fmt(v: float) -> str:
    return "—" if not np.isfinite(v) else f"{v:.3g}"


def markdown(summary: pd.DataFrame, conv: pd.DataFrame | None = None, source: str = "") -> str:
    """The report's "Fidelity" section: every headline per setting beside the paper, then the convergence legs.

    Parameters
    ----------
    summary : pandas.DataFrame
        The table of `summarise`.
    conv : pandas.DataFrame, optional
        The table of `convergence`.
    source : str
        The file the tables were read from, named in the section ("" to omit).

    Returns
    -------
    str
        Markdown text ending in a newline.
    """
    lines = ["## Fidelity: simulated headline numbers against the experiment", ""]
    if source:
        lines += [f"From `{source}` (benchmarks/fidelity.py; mean over seeds ± error of the mean, never below the "
                  "seed scatter pooled over settings ÷ √seeds (column error_from); verdicts as in "
                  "postproc.fidelity: relative tolerance 10% for the calibrated v_θ decay rates, 25% for D/γ̇, 20% "
                  "for D_θθ/D_rr, 5° beyond the paper's angle range).", ""]
    lines += ["| quantity | role | paper | setting | mean ± error | seeds | I at the wheel | verdict |",
              "|---|---|---|---|---|---|---|---|"]
    for _, r in summary.iterrows():
        h = BY_KEY.get(r["quantity"])
        paper = h.paper_text if h else _fmt(r["paper"])
        label = h.label if h else r["quantity"]
        lines.append(f"| {label} | {r['role']} | {paper} | {r['setting']} | {_fmt(r['mean'])} ± {_fmt(r['error'])} | "
                     f"{int(r['n_seeds'])} | {_fmt(r['I_wheel'])} | {r['verdict']} |")
    if conv is not None and len(conv):
        lines += ["", "Convergence legs (one thing varied from the base setting; converged = change within 2σ):", "",
                  "| leg | quantity | change ± error | relative | seeds (base, leg) | verdict |", "|---|---|---|---|---|---|"]
        for _, r in conv.iterrows():
            lines.append(f"| {r['leg']} | {r['quantity']} | {_fmt(r['change'])} ± {_fmt(r['change_err'])} | "
                         f"{_fmt(r['relative_change'])} | {int(r['n_seeds_base'])}, {int(r['n_seeds'])} | {r['verdict']} |")
    return "\n".join(lines) + "\n"
