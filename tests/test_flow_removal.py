"""The profile that "current" flow removal interpolates (AnalysisParameters.flow_bin_width), tested on walkers with an
exactly known tensor: D_rr = D_tt = 2e-3 d^2/s, D_rt = 0, in band's flow v(r) = 0.28 exp(-0.53 r) d/s (R_i 44.6 d).

Linear interpolation of omega(r) through 1 d bin means leaves a residual flow whose slope is a spurious shear; it
couples to the radial steps as a positive D_rt. Over bins 2-9 d and three seeds (the same trajectories analysed
twice) the 1 d profile adds D_rt = +0.78%, +1.05%, +0.92% of D_rr (MSD, 5-30 s) and +1.8-2.5% (Green-Kubo, 20-60 s)
against the 0.25 d profile, whose D_rt is -0.4% ± 0.2% (MSD) and -0.1% ± 0.1% (GK) of D_rr.
"""
import numpy as np
import pytest

from postproc.analysis import AnalysisParameters, GreenKubo, PolarMSD, VelocityProfile, as_source, run_together
from postproc.synthetic import random_walk

D, V0, K = 2e-3, 0.28, 0.53


def _far_drt(src, flow_bin_width):
    """Mean D_rt / D over bins 2-9 d (MSD over 5-30 s, Green-Kubo over 20-60 s) with the given flow profile."""
    p = AnalysisParameters(fit_window=(5.0, 30.0), gk_window=(20.0, 60.0), n_boot=0, flow_bin_width=flow_bin_width)
    prof = VelocityProfile(src, p).run()
    msd, gk = PolarMSD(src, p, profile=prof), GreenKubo(src, p, profile=prof)
    run_together(msd, gk)
    out = {}
    for name, tab in (("msd", msd.results.diffusivity), ("gk", gk.results.diffusivity)):
        sel = (tab["r_lo"] >= 2) & (tab["r_hi"] <= 9)
        out[name] = float(tab.loc[sel, "D_rt"].mean()) / D
    return out, prof


def test_a_fine_flow_profile_removes_the_spurious_shear_coupling():
    fine, coarse = [], []
    for seed in range(3):
        tr = random_walk(n_grains=4000, n_frames=201, frame_dt=1.0, D=((D, 0), (0, D)), wheel_radius=44.6,
                         r_range=(0.0, 12.0), v_profile=lambda r: V0 * np.exp(-K * r), seed=seed, flow_at="mid")
        src = as_source(tr)
        f, prof = _far_drt(src, 0.25)
        c, _ = _far_drt(src, 1.0)
        fine.append(f)
        coarse.append(c)
        assert np.allclose(np.diff(prof.results.flow_profile["r_lo"]), 0.25)  # the flow on 0.25 d bins
    for m, shift in (("msd", 0.005), ("gk", 0.012)):
        d = np.array([c[m] - f[m] for c, f in zip(coarse, fine)])
        assert (d > shift).all(), (m, d)  # the same trajectories: the 1 d profile's spurious D_rt, every seed
        assert abs(np.mean([f[m] for f in fine])) < 0.007, (m, fine)  # the truth, 0, within ~3 se


def test_flow_bin_width_must_be_positive():
    tr = random_walk(n_grains=50, n_frames=20, seed=0)
    with pytest.raises(ValueError, match="flow_bin_width must be > 0 d"):
        VelocityProfile(tr, AnalysisParameters(flow_bin_width=0.0)).run()


def test_thin_bins_with_too_few_grains_are_left_out_of_the_flow_profile():
    """A lone grain far out gives its thin bins an omega of its own motion: left out (NaN, interpolated across),
    while the 1 d profile (profile.csv, Fig. 2) keeps its bin."""
    from postproc.analysis import MIN_FLOW_GRAINS
    from postproc.tracks import Tracks

    many = random_walk(n_grains=300, n_frames=40, frame_dt=1.0, D=((D, 0), (0, D)), r_range=(0.0, 4.0), seed=1)
    lone = random_walk(n_grains=1, n_frames=40, frame_dt=1.0, D=((1e-6, 0), (0, 1e-6)), r_range=(9.5, 9.51), seed=2)
    tr = Tracks(r=np.c_[many.r, lone.r], theta=np.c_[many.theta, lone.theta], wheel_radius=many.wheel_radius,
                frame_dt=1.0, ids=np.arange(1, 302), diameter=np.ones(301))
    res = VelocityProfile(tr, AnalysisParameters(flow_bin_width=0.125)).run().results
    flow, prof = res.flow_profile, res.profile
    far = flow["r_lo"] >= 9
    assert (flow.loc[far & (flow["n"] > 0), "n"] < MIN_FLOW_GRAINS).all() and flow.loc[far, "omega"].isna().all()
    assert flow.loc[(flow["r_lo"] >= 0.5) & (flow["r_hi"] <= 3.5), "omega"].notna().all()
    assert prof.loc[prof["r_lo"] == 9, "omega"].notna().all()  # the measurement profile is left as it is
