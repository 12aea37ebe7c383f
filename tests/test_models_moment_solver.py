"""The Fokker-Planck moment solver (postproc.models.moment_solver): Eqs. 2-4, convergence order, vs the walk."""
import numpy as np
import pytest

from postproc.models.fields import paper_walk_fields, uniform_shear_fields
from postproc.models.moment_solver import solve_moments
from postproc.models.random_walk import random_walk
from postproc.models.shear_moments import uniform_shear_moments

D_XX, D_XY, D_YY, SHEAR = 0.02, 0.004, 0.01, 0.1
GRIDS = [(0.2, 1), (0.1, 2), (0.05, 4), (0.025, 8)]  # (h in d, time steps per s): dt refined with h


def _uniform(h, sub, **kw):
    f = uniform_shear_fields(SHEAR, D_XX, D_XY, D_YY, v_wall=SHEAR * 25)
    return solve_moments(f, r0_range=(24, 26), bin_width=2, t_max=50, dt_out=1, h=h, substeps=sub, r_max=50, **kw)


@pytest.fixture(scope="module")
def uniform_runs():
    return [_uniform(h, s, initial_velocity="walker") for h, s in GRIDS]


def _rel_err(d):
    t = d.t.to_numpy()
    xx, xy, yy = uniform_shear_moments(t, D_XX, D_XY, D_YY, -SHEAR)
    return np.array([np.abs(d.msd_rr - yy).max() / yy.max(), np.abs(d.msd_rt - xy).max() / np.abs(xy).max(),
                     np.abs(d.msd_tt - xx).max() / xx.max()])


def test_solver_matches_eqs_2_4_second_order(uniform_runs):
    errs = np.array([_rel_err(d[d.flow_removal == "initial"]) for d in uniform_runs])
    assert errs[0, 0] < 1e-10  # <yy> is exact: constant D, far wall
    # <xy>, <xx> (with the t^2 and t^3 Taylor terms): relative error O(dt^2) (space is exact for linear
    # v and constant D), measured 7e-7 and 1.4e-5 at dt = 1/8 s; order 2.6/2.1 then 2.01/2.00
    assert np.all(errs[-1, 1:] < 3e-5), errs
    order = np.log2(errs[:-1, 1:] / errs[1:, 1:])
    assert np.all((order[1:] > 1.8) & (order[1:] < 2.2)), order


def test_flow_removals_consistent(uniform_runs):
    d = uniform_runs[-1]
    cur = d[d.flow_removal == "current"]
    np.testing.assert_allclose(cur.msd_tt, 2 * D_XX * cur.t, rtol=1e-10)  # v = 0 system: pure diffusion
    np.testing.assert_allclose(cur.msd_rt, 2 * D_XY * cur.t, rtol=1e-10)
    none, ini = d[d.flow_removal == "none"], d[d.flow_removal == "initial"]
    # raw = initial + <v(r0)^2> t^2 for unbounded uniform shear (no mean drift), r0 uniform in 24..26 d
    v2 = np.mean((SHEAR * (25 - np.linspace(24, 26, 40001))) ** 2)
    np.testing.assert_allclose(none.msd_tt.to_numpy() - ini.msd_tt.to_numpy(), v2 * ini.t**2, rtol=2e-3, atol=3e-5)
    binmean = _uniform(0.05, 4)  # v0 = bin mean: adds var(v(r0)) t^2 to the per-walker removal
    bm = binmean[binmean.flow_removal == "initial"]
    np.testing.assert_allclose(bm.msd_tt.to_numpy() - ini.msd_tt.to_numpy(), v2 * ini.t**2, rtol=2e-3, atol=3e-5)


@pytest.fixture(scope="module")
def paper_runs():
    f = paper_walk_fields()
    kw = dict(r0_range=(0, 6), bin_width=2, t_max=60, r_max=30)
    runs = {h: solve_moments(f, h=h, substeps=s, **kw) for h, s in [(0.2, 1), (0.1, 2), (0.05, 4), (0.025, 8)]}
    return f, kw, runs


def test_solver_convergence_order_with_wall(paper_runs):
    _, _, runs = paper_runs
    cols = ["msd_rr", "msd_tt", "msd_rt"]
    u = {h: runs[h][runs[h].flow_removal == "initial"][cols].to_numpy() for h in runs}
    hs = sorted(u, reverse=True)
    diffs = [np.abs(u[a] - u[b]).max(axis=0) for a, b in zip(hs[:-1], hs[1:])]
    order = np.log2(np.array(diffs[:-1]) / np.array(diffs[1:]))  # Richardson, per quantity
    assert np.all((order > 1.7) & (order < 2.3)), order  # measured 1.99-2.01


def test_solver_space_order_with_wall(paper_runs):
    f, kw, _ = paper_runs
    cols = ["msd_rr", "msd_tt", "msd_rt"]
    u = [solve_moments(f, h=h, substeps=16, **kw).query("flow_removal == 'initial'")[cols].to_numpy()
         for h in (0.4, 0.2, 0.1)]  # dt = 1/16 s fixed: the h^2 error dominates
    order = np.log2(np.abs(u[0] - u[1]).max(axis=0) / np.abs(u[1] - u[2]).max(axis=0))
    assert np.all((order > 1.85) & (order < 2.15)), order  # measured 1.97-2.05


def test_solver_matches_walk_with_wall_within_mc_error(paper_runs):
    f, kw, runs = paper_runs
    lags = [5, 20, 60]
    walk = random_walk(f, n_walkers=60_000, n_steps=60, substeps=8, r0_range=kw["r0_range"],
                       bin_width=kw["bin_width"], seed=2, lags=lags)
    for conv, solver in (("ito", runs[0.05]), ("fick", solve_moments(f, h=0.05, substeps=4, convention="fick", **kw))):
        m = walk.merge(solver[solver.lag.isin(lags)], on=["r_lo", "lag", "flow_removal"], suffixes=("_w", "_s"))
        assert len(m) == 3 * 3 * 3
        z = np.concatenate([(m[f"msd_{c}_w"] - m[f"msd_{c}_s"]) / m[f"msd_{c}_se_w"] for c in ("rr", "tt", "rt")])
        if conv == "ito":  # the walk's own time-step bias (dt = 1/8 s) is < 1 MC error here
            assert np.all(np.abs(z) < 4.5), np.abs(z).max()
        else:  # the Fick form (extra drift dD/dr) is a different model: far outside the MC error
            assert np.abs(z).max() > 10


def test_bad_input(paper_runs):
    f, kw, runs = paper_runs
    with pytest.raises(ValueError, match="multiples of h"):
        solve_moments(f, r0_range=(0, 1.03), bin_width=1.03, h=0.05)
    with pytest.raises(ValueError, match="convention"):
        solve_moments(f, convention="stratonovich")
    d = runs[0.05]
    assert (d[d.flow_removal == "none"].msd_rr > 0).all()
