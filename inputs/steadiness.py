"""The shear stage's trend test: are wheel torque and grain pressure flat at the end of the shear?

The deck stops the shear when two successive chunk means of torque and pressure agree within
``protocol.steady_tolerance``. That alone accepts a slow drift (a pressure falling a few percent per
chunk for revolutions). This test looks at the trend instead: over the last half revolution of the
shear (or the last half of the stage, if it was shorter), a straight line is fitted to the trace
``shear_trace.dat`` (means over a fifth of a chunk) of torque and of pressure. A quantity is *flat*
when the fitted change over that window is within 2 standard errors of zero, or smaller than
``steady_tolerance`` times its mean. The state is steady when both are flat. A window shorter than
MIN_WINDOW_REVOLUTIONS (a short test run's shear) is not judged: 'flat' is None and the deck's verdict stands.

Units: torque and pressure in sim units (force d, force/d), the window in wheel revolutions.
The standard error comes from the fit's residuals and treats the trace points as independent, so
correlated noise makes the test stricter, not laxer.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from scipy.stats import linregress

TRACE_FILE = "shear_trace.dat"
WINDOW_REVOLUTIONS = 0.5
MIN_WINDOW_REVOLUTIONS = 0.25
MIN_POINTS = 4


def read_trace(path: str | Path) -> np.ndarray:
    """Rows of step, torque, pressure from a LAMMPS fix ave/time file (comment lines skipped).

    Parameters
    ----------
    path : str or Path
        The shear stage's shear_trace.dat (it may have no rows yet).

    Returns
    -------
    numpy.ndarray
        (n, 3): timestep, wheel torque (force d, sim units), grain pressure (force per d, sim units); (0, 3)
        for a file without rows.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # an empty file (no row yet) is an empty trace
        rows = np.loadtxt(path, comments="#", ndmin=2)
    return rows[:, :3] if rows.size else np.empty((0, 3))


def _line_change(t: np.ndarray, y: np.ndarray, span: float) -> tuple[float, float, float]:
    """(mean, fitted change over `span`, its standard error) of y against t (scipy.stats.linregress)."""
    fit = linregress(t, y)
    return float(y.mean()), float(fit.slope * span), float(fit.stderr * span)


def trend(trace: np.ndarray, steps_per_revolution: float, tolerance: float,
          window_revolutions: float = WINDOW_REVOLUTIONS) -> dict:
    """The trend verdict for a shear trace (rows step, torque, pressure).

    Parameters
    ----------
    trace : numpy.ndarray
        (n, 3) rows of timestep, torque (force d), pressure (force per d), sim units (read_trace).
    steps_per_revolution : float
        Steps per wheel revolution (wheel_period / dt).
    tolerance : float
        A quantity is also flat when its fitted change is below this fraction of its mean (dimensionless).
    window_revolutions : float
        Length of the fitted window at the end of the trace, in wheel revolutions (at most half the trace).

    Returns
    -------
    dict
        'flat' (bool, or None when not judged), 'window_revolutions' (revolutions), 'n_points', and per
        quantity 'torque' / 'pressure' a dict of 'mean', 'change' (fitted change over the window), 'change_err'
        (1 sigma), in the quantity's sim units, 'relative_change' (dimensionless) and 'flat'. For an empty trace
        or fewer than MIN_POINTS trace rows in the window 'flat' is False, for a window under
        MIN_WINDOW_REVOLUTIONS it is None, and 'reason' says why (the per-quantity entries are then absent).
    """
    if len(trace) == 0:
        return {"flat": False, "reason": "empty shear trace", "n_points": 0}
    step = trace[:, 0]
    span_steps = min(window_revolutions * steps_per_revolution, 0.5 * (step[-1] - 0.0))
    sel = step > step[-1] - span_steps
    out: dict = {"window_revolutions": float(span_steps / steps_per_revolution), "n_points": int(sel.sum())}
    if span_steps < MIN_WINDOW_REVOLUTIONS * steps_per_revolution:
        out.update(flat=None, reason=f"not judged: a window of {out['window_revolutions']:.3g} revolutions "
                                     f"(< {MIN_WINDOW_REVOLUTIONS}) says nothing about a trend")
        return out
    if sel.sum() < MIN_POINTS:
        out.update(flat=False, reason=f"only {int(sel.sum())} trace rows in the window (need {MIN_POINTS})")
        return out
    flat_all = True
    for col, name in ((1, "torque"), (2, "pressure")):
        mean, change, err = _line_change(step[sel], trace[sel, col], span_steps)
        flat = abs(change) <= max(2.0 * err, tolerance * abs(mean))
        out[name] = {"mean": mean, "change": change, "change_err": err,
                     "relative_change": change / mean if mean else float("nan"), "flat": bool(flat)}
        flat_all &= flat
    out["flat"] = bool(flat_all)
    return out


def shear_trend(run_dir: str | Path, steps_per_revolution: float, tolerance: float) -> dict:
    """trend() of run_dir/shear_trace.dat.

    Parameters
    ----------
    run_dir : str or Path
        The run directory.
    steps_per_revolution : float
        Steps per wheel revolution.
    tolerance : float
        As for trend (protocol.steady_tolerance, dimensionless).

    Returns
    -------
    dict
        trend's verdict; {'flat': False, 'reason': ..., 'n_points': 0} when the file is missing.
    """
    path = Path(run_dir) / TRACE_FILE
    if not path.is_file():
        return {"flat": False, "reason": f"{path} does not exist", "n_points": 0}
    return trend(read_trace(path), steps_per_revolution, tolerance)


def trend_words(trend: dict) -> str:
    """One line for a log: each quantity's relative change over the window and its 1-sigma error.

    Parameters
    ----------
    trend : dict
        A verdict from trend or shear_trend.

    Returns
    -------
    str
        E.g. 'torque +1.2% +- 0.8%, pressure -0.3% +- 0.5%', or the verdict's reason.
    """
    if "reason" in trend:
        return trend["reason"]
    return ", ".join(f"{q} {trend[q]['relative_change']:+.1%} +- {trend[q]['change_err'] / abs(trend[q]['mean']):.1%}"
                     for q in ("torque", "pressure") if trend[q]["mean"])
