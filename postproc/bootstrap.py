"""The bootstrap over grains: its resampling units (azimuthal sectors at each time origin) and resamples of sums.

Neighbouring grains move together, so the units are patches of neighbours, not random grains: origin_sectors puts
each (time origin, grain) pair in the azimuthal sector where the grain is at that origin, one lab-fixed set of
sectors for every bin. A unit then holds the grains that are neighbours at that origin, even where shear has mixed
them since (near the wheel); and a resample, drawn once for all bins, keeps the bins' correlations (the same place
at the same time is one unit), so means and fits over bins take their CIs from it (samples_table). Sums per unit
(postproc.correlate) are resampled with replacement (group_weights, resample_sums) by postproc.diffusion and
postproc.greenkubo.

Limits: a grain whose lag window carries it across a sector edge is split between two units (at band's wheel a
grain moves ~3 d in the MSD's 30 s and ~18 d in Green-Kubo's 185 s, against sectors ~9 d wide); sectors are
shorter than the streamwise correlated strips. Origins at one place but far apart in time share a unit, although
they are nearly independent (conservative).

Units: angles in rad.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

MIN_RESAMPLES = 100  # joint resamples that a mean's or a fit's CI needs (every bin it uses defined in them) ...
MAX_DROPPED = 0.05  # ... and the largest fraction of all resamples left out for an undefined bin; else it falls back


def origin_sectors(theta: np.ndarray, n_groups: int) -> np.ndarray:
    """Contiguous azimuthal sectors of angles: the bootstrap's resampling unit of each (origin, grain) pair.

    Neighbouring grains move together (collective motion), so resampling random grain groups treats correlated
    grains as independent (in `band tooth gap 0` its per-bin MSD CIs are 1.3-3x narrower than sectors'); a sector
    holds a patch of neighbours, and sectors far apart are nearly independent. Taken at each origin, not at a
    grain's first angle, it keeps the patch together where shear mixes grains over the run
    (tests/test_bootstrap_sectors.py). A unit depends on its own grain's track only, so chunks of grains
    (postproc.streaming) get the units the whole trajectory would.

    Parameters
    ----------
    theta : numpy.ndarray
        Angles in rad, any shape (e.g. (n_frames, n_grains)); NaN where unknown.
    n_groups : int
        Number of sectors over 2 pi (>= 1).

    Returns
    -------
    numpy.ndarray
        int64 of theta's shape, the sector in 0..n_groups-1 (0 where the angle is unknown).
    """
    n = max(1, int(n_groups))
    th = np.array(theta, dtype=np.float64)  # one float64 temporary of theta's shape, then the int64 result
    np.nan_to_num(th, copy=False)
    np.mod(th, 2 * np.pi, out=th)
    th *= n / (2 * np.pi)
    out = th.astype(np.int64)
    del th
    return np.minimum(out, n - 1, out=out)


def enough_resamples(defined: np.ndarray) -> bool:
    """Whether the joint resamples in which every bin a statistic uses is defined can give its CI.

    At least MIN_RESAMPLES of them, and at most MAX_DROPPED of all left out (leaving out the resamples in which a
    bin is undefined conditions the rest, and narrows the CI when many are).

    Parameters
    ----------
    defined : numpy.ndarray
        (n_boot,) bool, one per resample.

    Returns
    -------
    bool
    """
    defined = np.asarray(defined, dtype=bool)
    n = int(defined.sum())
    return n >= MIN_RESAMPLES and (defined.size - n) <= MAX_DROPPED * defined.size


def group_weights(group_sums: np.ndarray, n_boot: int, seed: int) -> np.ndarray:
    """Bootstrap multiplicities of the units (sectors): the units that hold data, drawn with replacement.

    As many are drawn as hold grains; a group without any (e.g. a sector outside a partial selection) never is.

    Parameters
    ----------
    group_sums : numpy.ndarray
        (G, ...) per-group sums.
    n_boot : int
        Number of resamples.
    seed : int
        Seed of numpy's default_rng.

    Returns
    -------
    numpy.ndarray
        (n_boot, G) float64 multiplicities (0 for the empty groups).
    """
    G = group_sums.shape[0]
    full = group_sums.reshape(G, -1).any(1)
    k = np.zeros((n_boot, G))
    n = int(full.sum())
    if n:
        k[:, full] = np.random.default_rng(seed).multinomial(n, np.full(n, 1.0 / n), size=n_boot)
    return k


def resample_sums(weights: np.ndarray, group_sums: np.ndarray) -> np.ndarray:
    """Bootstrap sums: the weighted sum of the group sums for each resample, one BLAS product.

    Parameters
    ----------
    weights : numpy.ndarray
        (n_boot, G) multiplicity of each group in each resample.
    group_sums : numpy.ndarray
        (G, ...) per-group sums (any units).

    Returns
    -------
    numpy.ndarray
        (n_boot, ...) resampled sums, in the units of group_sums.
    """
    G = group_sums.shape[0]
    return (weights @ group_sums.reshape(G, -1)).reshape((weights.shape[0],) + group_sums.shape[1:])


def samples_table(diff: pd.DataFrame, samples: np.ndarray) -> pd.DataFrame:
    """diffusivity_boot.csv: the joint bootstrap tensors of every bin, one row per (resample, bin).

    A resample draws the units once for all bins, so the rows of one resample keep the bins' correlations: a mean
    over bins takes its CI from the resampled means (postproc.report.bin_means).

    Parameters
    ----------
    diff : pandas.DataFrame
        The diffusivity table the samples belong to (r_lo, r_hi in d, one row per bin).
    samples : numpy.ndarray
        (n_boot, n_bins, 3) D_rr, D_tt, D_rt in d^2/s (postproc.diffusion.bootstrap_tensors).

    Returns
    -------
    pandas.DataFrame
        resample, r_lo, r_hi (d), D_rr, D_tt, D_rt (d^2/s).
    """
    S = np.asarray(samples, dtype=np.float64)
    nb, k = S.shape[0], len(diff)
    if S.ndim != 3 or S.shape[1:] != (k, 3):
        raise ValueError(f"samples_table: samples must be (n_boot, {k}, 3) for this table, got {S.shape}")
    return pd.DataFrame(dict(resample=np.repeat(np.arange(nb), k), r_lo=np.tile(diff["r_lo"].to_numpy(), nb),
                             r_hi=np.tile(diff["r_hi"].to_numpy(), nb), D_rr=S[..., 0].ravel(),
                             D_tt=S[..., 1].ravel(), D_rt=S[..., 2].ravel()))


def samples_from_table(boot: pd.DataFrame, diff: pd.DataFrame) -> np.ndarray:
    """The joint bootstrap tensors of a diffusivity_boot.csv (samples_table), aligned with diff's rows.

    Parameters
    ----------
    boot : pandas.DataFrame
        resample, r_lo (d), D_rr, D_tt, D_rt (d^2/s), as samples_table writes it.
    diff : pandas.DataFrame
        The diffusivity table whose bins (r_lo, d) the rows follow.

    Returns
    -------
    numpy.ndarray
        (n_boot, len(diff), 3) D_rr, D_tt, D_rt in d^2/s (NaN for a bin the table does not hold).
    """
    key = np.round(boot["r_lo"].to_numpy(np.float64), 9)
    rows = pd.Index(np.round(diff["r_lo"].to_numpy(np.float64), 9))
    wide = [boot.assign(key=key).pivot(index="key", columns="resample", values=c).reindex(rows).to_numpy(np.float64).T
            for c in ("D_rr", "D_tt", "D_rt")]
    return np.stack(wide, -1)


def stack_samples(parts: list) -> np.ndarray | None:
    """Joint resamples of several independent runs' tables, stacked along the bins as their tables are stacked.

    Runs from different packings share no grains, so a resample of one drawn with a resample of another is a joint
    draw of the stacked table: the stack keeps each run's bins' correlations and makes the runs independent. The
    analyses draw their resamples with one seed (postproc.diffusion), so runs with as many units draw the same
    multiplicities in resample i; each run after the first is therefore paired in a fixed random order of its
    resamples (a permutation seeded by its place in the list), then the stack is cut to the fewest resamples any
    run has. Runs that share a packing (one protocol seed) are not independent: their stack understates the error.

    Parameters
    ----------
    parts : list of numpy.ndarray or None
        Per run, its (n_boot, n_bins, 3) samples (samples_from_table), in the order the tables are stacked.

    Returns
    -------
    numpy.ndarray or None
        (min n_boot, total bins, 3) in the parts' units; None when a run has no resamples (or there is no run).
    """
    if not parts or any(p is None or not np.shape(p)[0] for p in parts):
        return None
    n = min(np.shape(p)[0] for p in parts)
    order = [np.arange(np.shape(p)[0]) if k == 0 else np.random.default_rng(k).permutation(np.shape(p)[0])
             for k, p in enumerate(parts)]
    return np.concatenate([np.asarray(p, dtype=np.float64)[o[:n]] for p, o in zip(parts, order)], axis=1)
