"""The bootstrap over grains: its resampling units (azimuthal sectors of grains) and resamples of their sums.

Neighbouring grains move together, so the units are patches of neighbours, not random grains: sector_groups puts
each grain in the azimuthal sector of its first known angle. Sums per group (postproc.correlate) are then
resampled with replacement (group_weights, resample_sums) by postproc.diffusion and postproc.greenkubo.

Limit: a grain's sector is fixed by its first angle, so where shear and radial wander mix grains (within ~5 d of
the wheel, over a few hundred seconds) a sector's grains stop being neighbours and the CIs there are still too
narrow; sectors (~9 d at the wheel of `band`) are also shorter than the streamwise correlated strips.

Units: angles in rad.
"""
from __future__ import annotations

import numpy as np


def sector_groups(theta: np.ndarray, n_groups: int) -> np.ndarray:
    """Grains in contiguous azimuthal sectors of their first known angle (the bootstrap's resampling units).

    Neighbouring grains move together (collective motion), so resampling random grain groups treats correlated
    grains as independent (in `band tooth gap 0` its per-bin MSD CIs are 1.3-3x narrower than the sectors'); a
    sector holds a patch of neighbours, and sectors far apart are nearly independent. A grain's group depends on its own track only, so chunks of grains
    (postproc.streaming) get the groups the whole trajectory would.

    Parameters
    ----------
    theta : numpy.ndarray
        (n_frames, n_grains) angles in rad (NaN where unknown), or (n_grains,) first angles.
    n_groups : int
        Number of sectors over 2 pi (>= 1).

    Returns
    -------
    numpy.ndarray
        (n_grains,) int64, the sector of each grain in 0..n_groups-1 (0 for a grain never seen).
    """
    th = np.asarray(theta)
    if th.ndim == 2:
        seen = np.isfinite(th)
        first = np.argmax(seen, axis=0) if th.shape[0] else np.zeros(th.shape[1], dtype=np.int64)
        th = np.where(seen.any(0), th[first, np.arange(th.shape[1])] if th.shape[0] else 0.0, 0.0)
    th = th.astype(np.float64)
    n = max(1, int(n_groups))
    return np.minimum((np.mod(np.nan_to_num(th), 2 * np.pi) / (2 * np.pi) * n).astype(np.int64), n - 1)


def group_weights(group_sums: np.ndarray, n_boot: int, seed: int) -> np.ndarray:
    """Bootstrap multiplicities of the grain groups: the groups that hold grains, drawn with replacement.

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
