"""The paper's random walk (postproc.models.random_walk)."""
import numpy as np
import pytest

from postproc.models.fields import paper_walk_fields, uniform_shear_fields
from postproc.models.random_walk import MSD_COLUMNS, random_walk
from postproc.models.shear_moments import uniform_shear_moments

D_XX, D_XY, D_YY, SHEAR = 0.02, 0.004, 0.01, 0.1


@pytest.fixture(scope="module")
def uniform_walk():
    f = uniform_shear_fields(SHEAR, D_XX, D_XY, D_YY, v_wall=SHEAR * 100.5)
    return random_walk(f, n_walkers=50_000, n_steps=80, r0_range=(100, 101), bin_width=1, reflect=False,
                       initial_velocity="walker", seed=5, lags=[10, 20, 40, 80])


def test_walk_matches_eqs_2_4_within_mc_error(uniform_walk):
    d = uniform_walk[uniform_walk.flow_removal == "initial"]
    t = d.t.to_numpy()
    xx, xy, yy = uniform_shear_moments(t, D_XX, D_XY, D_YY, -SHEAR)
    for col, exact in (("rr", yy), ("rt", xy), ("tt", xx)):
        z = (d[f"msd_{col}"].to_numpy() - exact) / d[f"msd_{col}_se"].to_numpy()
        assert np.all(np.abs(z) < 4), (col, z)
    # the Taylor terms are resolved: dropping the t^2 term of <xy> or the t^3 term of <xx> is >> MC error
    z_xy = (d.msd_rt.to_numpy() - 2 * D_XY * t) / d.msd_rt_se.to_numpy()
    z_xx = (d.msd_tt.to_numpy() - (xx - 2 / 3 * D_YY * SHEAR**2 * t**3)) / d.msd_tt_se.to_numpy()
    assert np.abs(z_xy[-1]) > 20 and np.abs(z_xx[-1]) > 20


def test_current_removal_is_pure_diffusion(uniform_walk):
    d = uniform_walk[uniform_walk.flow_removal == "current"]
    z = (d.msd_tt - 2 * D_XX * d.t) / d.msd_tt_se
    assert np.all(np.abs(z) < 4)
    assert list(uniform_walk.columns) == MSD_COLUMNS


@pytest.fixture(scope="module")
def paper_walks():
    """The paper's walk; the same with step lengths frozen at gamma_dot(r0) (with and without the wall)."""
    f = paper_walk_fields()
    kw = dict(n_walkers=40_000, n_steps=100, r0_range=(0, 4), bin_width=1, seed=7, lags=[5, 100])
    return (random_walk(f, **kw), random_walk(f, steps_at="initial", **kw),
            random_walk(f, steps_at="initial", reflect=False, **kw))


def _slopes(df, mode, col):
    """<.>/(2t) at t = 100 s over that at t = 5 s and the MC error of the ratio, per bin."""
    d = df[df.flow_removal == mode].sort_values(["r_lo", "lag"])
    m = d[f"msd_{col}"].to_numpy().reshape(-1, 2) / (2 * d.t.to_numpy().reshape(-1, 2))
    se = d[f"msd_{col}_se"].to_numpy().reshape(-1, 2) / (2 * d.t.to_numpy().reshape(-1, 2))
    ratio = m[:, 1] / m[:, 0]
    return ratio, ratio * np.hypot(se[:, 0] / m[:, 0], se[:, 1] / m[:, 1])


def test_paper_finding_subdiffusive_radial_superdiffusive_tangential(paper_walks):
    walk = paper_walks[0]
    ratio_r, se_r = _slopes(walk, "current", "rr")
    assert np.all(ratio_r[:2] < 1 - 5 * se_r[:2]) and ratio_r[0] < 0.8  # apparent sub-diffusion near the wheel
    ratio_t, se_t = _slopes(walk, "initial", "tt")
    assert ratio_t[0] > 1 + 5 * se_t[0] and ratio_t[0] > 2  # Taylor dispersion: super-diffusion


def test_uniform_step_lengths_give_straight_lines(paper_walks):
    walk, frozen, frozen_free = paper_walks
    for col in ("rr", "tt"):  # gamma_dot uniform along each path and no wall: straight within MC error
        ratio, se = _slopes(frozen_free, "current", col)
        assert np.all(np.abs(ratio - 1) < 4 * se), (col, ratio, se)
    ratio, se = _slopes(frozen, "current", "tt")  # tangential steps do not see the wall
    assert np.all(np.abs(ratio - 1) < 4 * se)
    # with the wall, radial curvature next to the wheel is much weaker than the shear-gradient's
    bend_wall = 1 - _slopes(frozen, "current", "rr")[0][0]
    bend_gradient = 1 - _slopes(walk, "current", "rr")[0][0]
    # (measured 0.07 vs 0.29 in 0-1 d; in 1-2 d the wall alone bends it by ~0.3, as reflected diffusion predicts)
    assert bend_gradient > 0.2 and abs(bend_wall) < 0.5 * bend_gradient, (bend_wall, bend_gradient)


def test_wall_reflects_and_bad_input():
    f = paper_walk_fields()
    d = random_walk(f, n_walkers=2000, n_steps=20, r0_range=(0, 1), bin_width=1, seed=1)
    assert (d.mean_r > 0).all()
    with pytest.raises(ValueError, match="bin_width"):
        random_walk(f, r0_range=(0, 1), bin_width=0.3)
    with pytest.raises(ValueError, match="substeps"):
        random_walk(f, substeps=0)
