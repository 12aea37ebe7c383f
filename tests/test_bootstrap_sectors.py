"""The MSD bootstrap's resampling units: azimuthal sectors at each time origin, holding neighbours that move together.

Synthetic walkers with an exactly known tensor, each grain's step the sum of its own white noise (D_own) and its
patch's (D_patch): D = D_own + D_patch. Random grain groups mix every patch into every group, so their bootstrap
misses the patch noise; sectors resample patches (whole ones, or halves where a patch straddles a sector edge, as
here).

- No flow, 64 patches fixed in the initial angle: over these 12 seeds (bins 1-7 d, D_rr and D_tt) the 95% CIs
  cover D in 81% (sectors; 91% over 40 further seeds) and 41% (random groups) of cases.
- A linear shear flow (V0 = 0.5 d/s at the wheel, 0 at 8 d) whose grains share the noise of the lab-fixed cell
  (32 sectors x 1 d rings, straddling the sectors and the bins) they are in at each step: shear and radial
  wander mix the grains of a first-angle sector over the 400 s. The sector at each origin (the default,
  postproc.bootstrap.origin_sectors) covers D in 88% and 81% of cases (seeds 0-11, 100-111), the sector of each
  grain's first angle in 72% and 68%; over the 8 seeds here 79% against 72%, with CIs 1.31x wider.
"""
import numpy as np
import pandas as pd
import pytest

from postproc import diffusion as pdiff
from postproc import msd as pmsd
from postproc.bootstrap import origin_sectors
from postproc.tracks import Tracks

D_OWN, D_PATCH, DT, R_I = 0.01, 0.03, 0.5, 40.0


def _patch_walk(seed, n_grains=3000, n_frames=81, n_patches=64):
    rng = np.random.default_rng(seed)
    r0, th0 = rng.uniform(0.0, 8.0, n_grains), rng.uniform(-np.pi, np.pi, n_grains)
    patch = origin_sectors(th0 + np.pi / n_patches, n_patches)  # patches straddle the 32 sectors' edges
    own = rng.normal(0.0, np.sqrt(2 * D_OWN * DT), (n_frames - 1, n_grains, 2))
    shared = rng.normal(0.0, np.sqrt(2 * D_PATCH * DT), (n_frames - 1, n_patches, 2))[:, patch]
    step = np.concatenate([np.zeros((1, n_grains, 2)), own + shared]).cumsum(0)
    r = r0 + step[..., 0]
    theta = th0 + step[..., 1] / (R_I + r0)  # steps of a few 0.1 d: R stays ~R_I + r0
    return Tracks(r=r, theta=theta, wheel_radius=R_I, frame_dt=DT, ids=np.arange(1, n_grains + 1),
                  diameter=np.ones(n_grains))


def _sheared_cell_walk(seed, v0=0.5, d_own=0.002, d_cell=0.038, n_grains=3000, n_frames=801, n_cells=32):
    """Walkers in the flow omega(r) = v0 / R_I (1 - r / 8 d) whose steps share the noise of their lab cell (n_cells
    sectors x 1 d rings, straddling the sectors and the bins); the profile table that removes the flow exactly
    (omega linear in r)."""
    rng = np.random.default_rng(seed)
    omega = lambda r: v0 / R_I * (1 - r / 8.0)
    r, th = np.empty((n_frames, n_grains)), np.empty((n_frames, n_grains))
    r[0], th[0] = rng.uniform(0.0, 8.0, n_grains), rng.uniform(-np.pi, np.pi, n_grains)
    for t in range(n_frames - 1):  # each step's cell depends on where the grains are: a loop over frames only
        cell = origin_sectors(th[t] + np.pi / n_cells, n_cells) * 12 + np.clip(np.floor(r[t] + 2.5), 0, 11).astype(int)
        step = (rng.normal(0.0, np.sqrt(2 * d_own * DT), (n_grains, 2))
                + rng.normal(0.0, np.sqrt(2 * d_cell * DT), (12 * n_cells, 2))[cell])
        r[t + 1] = r[t] + step[:, 0]
        mid = 0.5 * (r[t] + r[t + 1])  # the radius at which polar_coordinates removes the flow
        th[t + 1] = th[t] + omega(mid) * DT + step[:, 1] / (R_I + mid)
    profile = pd.DataFrame(dict(r_mean=[-50.0, 50.0], omega=[omega(-50.0), omega(50.0)]))
    tr = Tracks(r=r, theta=th, wheel_radius=R_I, frame_dt=DT, ids=np.arange(1, n_grains + 1),
                diameter=np.ones(n_grains))
    return tr, profile, d_own + d_cell


def _coverage(groups_of, walk=None, seeds=12, widths=None):
    hits = []
    for seed in range(seeds):
        tr, profile, D = walk(seed) if walk else (_patch_walk(seed), None, D_OWN + D_PATCH)
        edges = np.arange(0.0, 9.0)
        res = pmsd.compute_msd(tr, edges=edges, flow_removal="current" if walk else "none", profile=profile,
                               max_lag=21, keep_lag=21, groups=groups_of(tr), n_groups=32)
        tab = pdiff.diffusivity_table(res, (2.0, 10.0), samples=pdiff.bootstrap_tensors(res, (2.0, 10.0), 100, seed))
        sel = (tab["r_lo"] >= 1) & (tab["r_hi"] <= 7)  # away from the ends, where walkers leave the range
        for c in ("rr", "tt"):
            hits += list((tab.loc[sel, f"D_{c}_lo"] <= D) & (D <= tab.loc[sel, f"D_{c}_hi"]))
            if widths is not None:
                widths += list(tab.loc[sel, f"D_{c}_hi"] - tab.loc[sel, f"D_{c}_lo"])
    return float(np.mean(hits))


def test_sector_bootstrap_covers_a_tensor_with_collective_noise_where_random_groups_do_not():
    sectors = _coverage(lambda tr: None)  # the default: the sector at each origin
    random_groups = _coverage(lambda tr: np.random.default_rng(0).permutation(tr.n_grains) % 32)
    assert sectors >= 0.75, sectors
    assert random_groups <= 0.6, random_groups


def test_sectors_at_each_origin_cover_where_shear_has_mixed_the_first_angles_sectors():
    w_origin, w_first = [], []
    at_origin = _coverage(lambda tr: None, _sheared_cell_walk, seeds=8, widths=w_origin)
    at_first = _coverage(lambda tr: origin_sectors(tr.theta[0], 32), _sheared_cell_walk, seeds=8, widths=w_first)
    assert np.mean(w_origin) >= 1.2 * np.mean(w_first), (np.mean(w_origin), np.mean(w_first))
    assert at_origin >= 0.75 and at_origin > at_first, (at_origin, at_first)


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


def _msd_tables(seed):
    """One patch walk's MSD diffusivity table and its joint resamples (MSD slopes over 2-10 s)."""
    res = pmsd.compute_msd(_patch_walk(seed), edges=np.arange(0.0, 9.0), flow_removal="none", max_lag=21, keep_lag=21,
                           n_groups=32)
    S = pdiff.bootstrap_tensors(res, (2.0, 10.0), 200, seed)
    return pdiff.diffusivity_table(res, (2.0, 10.0), samples=S), S


def _gk_tables(seed):
    """The same through Green-Kubo (plateau over 2-10 s; white-noise steps: D from the first lag on)."""
    from postproc import greenkubo as pgk

    res = pgk.compute_vacf(_patch_walk(seed), edges=np.arange(0.0, 9.0), flow_removal="none", max_lag=21, keep_lag=21,
                           n_groups=32)
    S = pgk.gk_bootstrap_tensors(res, (2.0, 10.0), 200, seed)
    return pgk.green_kubo_table(res, (2.0, 10.0), samples=S), S


@pytest.mark.parametrize("tables", [_msd_tables, _gk_tables], ids=["msd", "green_kubo"])
def test_a_mean_over_bins_takes_its_ci_from_the_joint_resamples(tables):
    """The patches span every bin, so the bins' D are correlated: over 12 seeds x (D_rr, D_tt) the per-bin CIs
    combined as independent cover the mean over bins 1-7 d in 46% (MSD) and 50% (Green-Kubo) of cases, the joint
    resamples (diffusivity_boot.csv, diffusivity_gk_boot.csv) in 88% and 83%, with CIs 2.2x and 2.1x wider."""
    from postproc.bootstrap import samples_table
    from postproc.report.bin_means import mean_with_ci, resampled

    hits, widths = {"joint": [], "independent": []}, {"joint": [], "independent": []}
    for seed in range(12):
        tab, S = tables(seed)
        boot = samples_table(tab, S)
        sel = (tab["r_lo"] >= 1) & (tab["r_hi"] <= 7)
        for c in ("D_rr", "D_tt"):
            for how, samples in (("joint", resampled(boot, tab, c)), ("independent", None)):
                m, lo, hi = mean_with_ci(tab, c, sel, samples)
                hits[how].append(lo <= D_OWN + D_PATCH <= hi)
                widths[how].append(hi - lo)
    assert np.mean(hits["joint"]) >= 0.75 and np.mean(hits["independent"]) <= 0.6, hits
    assert np.mean(widths["joint"]) >= 1.5 * np.mean(widths["independent"]), widths


def test_green_kubo_table_from_given_resamples_equals_its_own_bootstrap():
    """green_kubo_table(samples=gk_bootstrap_tensors(...)) is the table it makes itself with the same seed: the
    analysis's CIs and its diffusivity_gk_boot.csv come from one set of draws."""
    from postproc import greenkubo as pgk

    res = pgk.compute_vacf(_patch_walk(3), edges=np.arange(0.0, 9.0), flow_removal="none", max_lag=21, keep_lag=21,
                           n_groups=32)
    own = pgk.green_kubo_table(res, (2.0, 10.0), n_boot=60, seed=5)
    given = pgk.green_kubo_table(res, (2.0, 10.0), samples=pgk.gk_bootstrap_tensors(res, (2.0, 10.0), 60, 5))
    pd.testing.assert_frame_equal(own, given)
    assert own["D_rr_lo"].notna().sum() >= 6
    few = pgk.compute_vacf(_patch_walk(3), edges=np.arange(0.0, 9.0), flow_removal="none", max_lag=21, keep_lag=11,
                           n_groups=32)  # the units keep lags to 5 s, the window ends at 10 s
    short = pgk.gk_bootstrap_tensors(few, (2.0, 10.0), 10, 0)
    assert short.shape == (10, 8, 3) and np.isnan(short).all()
    assert pgk.green_kubo_table(few, (2.0, 10.0), samples=short)["D_rr_lo"].isna().all()
