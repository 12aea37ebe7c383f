"""The MSD bootstrap's resampling units: azimuthal sectors of grains, which hold neighbours that move together.

Synthetic walkers with an exactly known tensor, each grain's step the sum of its own white noise (D_own) and its
patch's (D_patch; 64 patches, contiguous in the initial angle): D = D_own + D_patch. Random grain groups mix
every patch into every group, so their bootstrap misses the patch noise; sectors resample patches (whole ones,
or halves where a patch straddles a sector edge, as here). Over these 12 seeds (bins 1-7 d, D_rr and D_tt) the 95%
CIs cover D in 81% (sectors; 91% over 40 further seeds) and 41% (random groups) of cases. No flow: the limit of
sectors where shear mixes grains (postproc.bootstrap) is not tested here.
"""
import numpy as np

from postproc import diffusion as pdiff
from postproc import msd as pmsd
from postproc.bootstrap import sector_groups
from postproc.tracks import Tracks

D_OWN, D_PATCH, DT, R_I = 0.01, 0.03, 0.5, 40.0


def _patch_walk(seed, n_grains=3000, n_frames=81, n_patches=64):
    rng = np.random.default_rng(seed)
    r0, th0 = rng.uniform(0.0, 8.0, n_grains), rng.uniform(-np.pi, np.pi, n_grains)
    patch = sector_groups(th0 + np.pi / n_patches, n_patches)  # patches straddle the 32 sectors' edges
    own = rng.normal(0.0, np.sqrt(2 * D_OWN * DT), (n_frames - 1, n_grains, 2))
    shared = rng.normal(0.0, np.sqrt(2 * D_PATCH * DT), (n_frames - 1, n_patches, 2))[:, patch]
    step = np.concatenate([np.zeros((1, n_grains, 2)), own + shared]).cumsum(0)
    r = r0 + step[..., 0]
    theta = th0 + step[..., 1] / (R_I + r0)  # steps of a few 0.1 d: R stays ~R_I + r0
    return Tracks(r=r, theta=theta, wheel_radius=R_I, frame_dt=DT, ids=np.arange(1, n_grains + 1),
                  diameter=np.ones(n_grains))


def _coverage(groups_of):
    hits = []
    for seed in range(12):
        tr = _patch_walk(seed)
        edges = np.arange(0.0, 9.0)
        res = pmsd.compute_msd(tr, edges=edges, flow_removal="none", max_lag=21, keep_lag=21,
                               groups=groups_of(tr), n_groups=32)
        tab = pdiff.diffusivity_table(res, (2.0, 10.0), samples=pdiff.bootstrap_tensors(res, (2.0, 10.0), 100, seed))
        sel = (tab["r_lo"] >= 1) & (tab["r_hi"] <= 7)  # away from the ends, where walkers leave the range
        for c in ("rr", "tt"):
            hits += list((tab.loc[sel, f"D_{c}_lo"] <= D_OWN + D_PATCH) & (D_OWN + D_PATCH <= tab.loc[sel, f"D_{c}_hi"]))
    return float(np.mean(hits))


def test_sector_bootstrap_covers_a_tensor_with_collective_noise_where_random_groups_do_not():
    sectors = _coverage(lambda tr: sector_groups(tr.theta, 32))
    random_groups = _coverage(lambda tr: np.random.default_rng(0).permutation(tr.n_grains) % 32)
    assert sectors >= 0.75, sectors
    assert random_groups <= 0.6, random_groups


def test_only_groups_that_hold_grains_are_drawn():
    """A selection of part of the ring leaves most sectors empty: drawing them too made the resample's size random
    (and NaN where every drawn group was empty)."""
    from postproc.bootstrap import group_weights

    sums = np.zeros((6, 2, 3))
    sums[[0, 2, 5]] = 1.0
    k = group_weights(sums, 500, 0)
    assert (k[:, [1, 3, 4]] == 0).all() and (k.sum(1) == 3).all()
    assert set(np.unique(k[:, 0])) == {0.0, 1.0, 2.0, 3.0}
    assert (group_weights(np.zeros((4, 2)), 3, 0) == 0).all()
