"""Contact reading, strong network, fabric orientation, chain-diffusion verdict, `couette forces` CLI."""
import argparse
import json

import numpy as np
import pandas as pd
import pytest

from postproc import chain_diffusion, fabric
from postproc import contacts as C
from postproc import forces as F
from postproc.angles import wrap180


def _write_dump(path, blocks):
    """blocks: list of (step, rows (n, 7) or (n, 9): id_i id_j dist dx dy fx fy [ftx fty])."""
    with open(path, "w") as fh:
        for step, rows in blocks:
            extra = "".join(f" c_cpair[{k}]" for k in range(6, np.shape(rows)[1] - 1))
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\nITEM: BOX BOUNDS ff ff pp\n"
                     "-50 50\n-50 50\n-0.5 0.5\nITEM: ENTRIES index c_cprop[1] c_cprop[2] c_cpair[1] c_cpair[2] "
                     f"c_cpair[3] c_cpair[4] c_cpair[5]{extra}\n")
            for k, r in enumerate(rows, 1):
                fh.write(f"{k} {int(r[0])} {int(r[1])} " + " ".join(f"{v:.10g}" for v in r[2:]) + " \n")


def synthetic_contacts(phi0=25.0, n_strong=600, n_weak=900, n_blocks=3, sense=1, wheel_radius=30.0, seed=0,
                       spread=12.0):
    """Disjoint pairs in an annulus: strong contacts at phi0 +- spread (deg from r-hat toward theta-hat),
    weak ones isotropic with small forces. Returns (ContactDump, x, y, ids, radius, types)."""
    rng = np.random.default_rng(seed)
    n = n_strong + n_weak
    a = 0.5
    blocks, X, Y = [], [], []
    for b in range(n_blocks):
        R = wheel_radius + rng.uniform(1, 10, n)
        al = rng.uniform(-np.pi, np.pi, n)  # lab angle of atom i
        phi = np.where(np.arange(n) < n_strong, phi0 + spread * rng.standard_normal(n), rng.uniform(-90, 90, n))
        f = np.where(np.arange(n) < n_strong, rng.uniform(2, 3, n), rng.uniform(0.0, 0.5, n))
        p = np.deg2rad(phi)
        # normal n = cos(phi) r-hat + sin(phi) theta-hat, theta-hat = sense * (-sin, cos)
        nx = np.cos(p) * np.cos(al) - sense * np.sin(p) * np.sin(al)
        ny = np.cos(p) * np.sin(al) + sense * np.sin(p) * np.cos(al)
        xi, yi = R * np.cos(al), R * np.sin(al)
        # contact point x_i - a n must sit at the angle al (approximately): place i so that it does
        xi, yi = xi + a * nx, yi + a * ny
        xj, yj = xi - 2 * a * nx, yi - 2 * a * ny
        ids_i, ids_j = 1 + 2 * np.arange(n), 2 + 2 * np.arange(n)
        rows = np.column_stack([ids_i, ids_j, np.full(n, 2 * a), 2 * a * nx, 2 * a * ny, f * nx, f * ny])
        blocks.append((b * 100, rows))
        xx, yy = np.empty(2 * n), np.empty(2 * n)
        xx[0::2], xx[1::2], yy[0::2], yy[1::2] = xi, xj, yi, yj
        X.append(xx)
        Y.append(yy)
    ids = np.arange(1, 2 * n + 1)
    return blocks, np.array(X), np.array(Y), ids, np.full(2 * n, a), np.ones(2 * n, int)


@pytest.fixture
def synth(tmp_path):
    def make(**kw):
        blocks, X, Y, ids, rad, types = synthetic_contacts(**kw)
        p = tmp_path / "contacts.dump"
        _write_dump(p, blocks)
        dump = C.read_contacts(str(p))
        return C.contact_table(dump, X, Y, ids, rad, types, wheel_radius=kw.get("wheel_radius", 30.0),
                               sense=kw.get("sense", 1), times=np.arange(dump.n_blocks) * 10.0)
    return make


def test_reader_round_trip(tmp_path):
    rows = np.array([[3, 7, 0.9, 0.5, -0.7, 10.0, -14.0], [4, 9, 0.95, -0.1, 0.94, -1.0, 9.4]])
    _write_dump(tmp_path / "c.dump", [(0, rows), (20300, rows[:1]), (40600, rows[:0])])
    d = C.read_contacts(str(tmp_path / "c.dump"))
    assert d.steps.tolist() == [0, 20300, 40600]
    assert d.entries["block"].tolist() == [0, 0, 1]
    assert d.entries["id_j"].tolist() == [7, 9, 7]
    np.testing.assert_allclose(d.entries[["dist", "dx", "dy", "fx", "fy"]].to_numpy()[:2], rows[:, 2:])
    assert not d.meta["tangential"] and (d.entries[["ftx", "fty"]] == 0).all().all()  # older dumps: normal force only
    tang = np.column_stack([rows, [[0.3, 0.2], [-1.5, -0.1]]])
    _write_dump(tmp_path / "t.dump", [(0, tang), (20300, tang[:1])])
    t = C.read_contacts(str(tmp_path / "t.dump"))
    assert t.meta["tangential"] and t.entries["block"].tolist() == [0, 0, 1]
    np.testing.assert_allclose(t.entries[["fx", "fy", "ftx", "fty"]].to_numpy()[:2], tang[:, 5:])


def test_reader_rejects_other_files(tmp_path):
    (tmp_path / "x.dump").write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS\n0 1\n0 1\n0 1\n"
                                     "ITEM: ATOMS id type x y\n1 1 0 0\n")
    with pytest.raises(ValueError, match="dump local"):
        C.read_contacts(str(tmp_path / "x.dump"))


@pytest.mark.parametrize("phi0,sense", [(25.0, 1), (-35.0, 1), (25.0, -1), (60.0, -1)])
def test_strong_network_orientation_within_2deg(synth, phi0, sense):
    tab = synth(phi0=phi0, sense=sense)
    # strong set recovered: forces 2-3 vs 0-0.5, mean in between
    assert tab["strong"].sum() == 3 * 600
    t = F.orientation_vs_time(tab, n_boot=50)
    assert np.all(np.abs(wrap180(t["phi_deg"] - phi0)) < 2.0)
    assert np.all((t["phi_lo"] <= t["phi_deg"]) & (t["phi_deg"] <= t["phi_hi"]))
    r = F.orientation_vs_r(tab, bin_width=2.0, n_boot=50)
    ok = r["n_strong"] > 100
    assert ok.sum() >= 4 and np.all(np.abs(wrap180(r.loc[ok, "phi_deg"] - phi0)) < 3.0)
    assert abs(F.summary(t)["phi_mean_deg"] - phi0) < 2.0
    # weak isotropic contacts pull the unweighted all-contact fabric's anisotropy down, not its angle sign
    assert np.all(t["anisotropy"] > 0.5)


def test_contact_geometry_radial_and_tangential(synth):
    tab = synth(phi0=0.0, spread=0.0)
    s = tab[tab["strong"]]
    np.testing.assert_allclose(s["n_r"].abs(), 1.0, atol=1e-6)
    assert np.all((s["r"] > 0.5) & (s["r"] < 10.5))
    tab = synth(phi0=90.0, spread=0.0, sense=-1)
    np.testing.assert_allclose(tab[tab["strong"]]["n_t"].abs(), 1.0, atol=1e-6)



@pytest.mark.parametrize("sense", [1, -1])
def test_the_tangential_force_enters_the_polar_components_with_its_sign(tmp_path, sense):
    """A dump with p1 p2: each contact's tangential force ft along the normal turned +90 deg in the lab. In the
    table the normal part of (f_r, f_t) is fn, the magnitude is |(fn, ft)|, and the part along the normal turned
    +90 deg in the (r-hat, theta-hat) frame is +ft when theta-hat is the lab's counter-clockwise direction
    (sense +1), -ft when it is clockwise; fn and the strong set stay the normal force's."""
    blocks, X, Y, ids, rad, types = synthetic_contacts(sense=sense)
    ft = np.linspace(-1.0, 1.0, len(blocks[0][1]))
    tang = []
    for step, rows in blocks:
        nx, ny = rows[:, 3] / rows[:, 2], rows[:, 4] / rows[:, 2]
        tang.append((step, np.column_stack([rows, -ft * ny, ft * nx])))
    _write_dump(tmp_path / "t.dump", tang)
    tab = C.contact_table(C.read_contacts(str(tmp_path / "t.dump")), X, Y, ids, rad, types, wheel_radius=30.0,
                          sense=sense)
    fn = np.concatenate([np.hypot(rows[:, 5], rows[:, 6]) for _, rows in blocks])
    f_t_all = np.tile(ft, len(blocks))
    np.testing.assert_allclose(tab["f_r"] * tab["n_r"] + tab["f_t"] * tab["n_t"], fn, atol=1e-9)
    np.testing.assert_allclose(np.hypot(tab["f_r"], tab["f_t"]), np.hypot(fn, f_t_all), atol=1e-9)
    np.testing.assert_allclose(-tab["f_r"] * tab["n_t"] + tab["f_t"] * tab["n_r"], sense * f_t_all, atol=1e-9)
    np.testing.assert_allclose(tab["fn"], fn, atol=1e-9)
    plain = synth_table(tmp_path, sense)
    assert (plain["strong"] == tab["strong"]).all()


def synth_table(tmp_path, sense):
    """The same synthetic contacts without tangential forces, as a contact table."""
    blocks, X, Y, ids, rad, types = synthetic_contacts(sense=sense)
    _write_dump(tmp_path / "n.dump", blocks)
    return C.contact_table(C.read_contacts(str(tmp_path / "n.dump")), X, Y, ids, rad, types, wheel_radius=30.0,
                           sense=sense)

def test_fabric_helpers():
    p = np.deg2rad(np.array([30.0, 30.0, -60.0]))
    Fm = fabric.fabric(np.cos(p), np.sin(p))
    assert abs(fabric.fabric_angle(Fm) - 30.0) < 1e-9
    assert abs(fabric.fabric_anisotropy(Fm) - 1 / 3) < 1e-9
    assert wrap180(135.0) == -45.0 and wrap180(-90.0) == 90.0


def _verdict_tables(phi_min, drt, chain=25.0, se_phi=3.0, se_d=1e-4):
    r = np.arange(0.0, 8.0)
    pm = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, phi_min_deg=phi_min, phi_min_lo=phi_min - 2 * se_phi,
                           phi_min_hi=phi_min + 2 * se_phi))
    ch = pd.DataFrame(dict(r_mid=r + 0.5, phi_deg=chain, phi_lo=chain - 5, phi_hi=chain + 5))
    df = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, D_rt=drt, D_rt_lo=drt - 2 * se_d, D_rt_hi=drt + 2 * se_d))
    return pm, ch, df


def test_verdict_pools_phi_min_and_drt_over_the_diffusive_bins_only():
    """With the MSD exponents in the table, bins from the first caged one out (alpha < 0.8) leave the phi_min and
    D_rt pools: a band with phi_min 24 deg and D_rt < 0 followed by cages at -60 deg and D_rt > 0 is reproduced.
    The chain angle itself stays pooled over every bin; the comparison uses the chain over phi_min's bins."""
    r = np.arange(0.0, 12.0)
    caged = r >= 6
    phi = np.where(caged, -60.0, 24.0)
    drt = np.where(caged, 5e-3, -1e-3)
    chain = np.where(caged, 45.0, 25.0)
    pm = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, phi_min_deg=phi, phi_min_lo=phi - 1, phi_min_hi=phi + 1))
    ch = pd.DataFrame(dict(r_mid=r + 0.5, phi_deg=chain, phi_lo=chain - 5, phi_hi=chain + 5))
    alpha = np.where(caged, 0.55, 1.0)
    df = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, D_rt=drt, D_rt_lo=drt - 1e-4, D_rt_hi=drt + 1e-4, alpha_rr=alpha,
                           alpha_tt=alpha))
    v = chain_diffusion.chain_diffusion_verdict(pm, ch, df)
    assert v["n_bins"] == 4 and v["phi_min_deg"] == pytest.approx(24.0) and v["D_rt"] == pytest.approx(-1e-3)
    assert v["verdict"] == "reproduced" and v["phi_min_at_chain"]
    assert v["chain_band_deg"] == pytest.approx(25.0)
    assert v["chain_deg"] == pytest.approx((4 * 25.0 + 6 * 45.0) / 10)  # every bin from 2 d, equal weights
    old = chain_diffusion.chain_diffusion_verdict(pm, ch, df.drop(columns=["alpha_rr", "alpha_tt"]))
    assert old["n_bins"] == 10 and old["verdict"] == "contradicted"  # without exponents: every bin, as before


def test_verdict_reproduced_contradicted_inconclusive():
    v = chain_diffusion.chain_diffusion_verdict(*_verdict_tables(22.0, -1e-3))
    assert v["verdict"] == "reproduced" and v["phi_min_positive"] and v["drt_negative"] and v["phi_min_at_chain"]
    assert abs(v["phi_min_deg"] - 22.0) < 1e-9 and v["n_bins"] == 6
    v = chain_diffusion.chain_diffusion_verdict(*_verdict_tables(-8.0, 1e-3))
    assert v["verdict"] == "contradicted"
    v = chain_diffusion.chain_diffusion_verdict(*_verdict_tables(1.0, 0.0, se_phi=10, se_d=1e-3))
    assert v["verdict"] == "inconclusive"
    walk = pd.DataFrame(dict(flow_removal="current", r_lo=np.arange(8.0), r_hi=np.arange(8.0) + 1, D_rt=2e-4,
                             D_rt_lo=1e-4, D_rt_hi=3e-4))
    v = chain_diffusion.chain_diffusion_verdict(*_verdict_tables(22.0, -1e-3), walk=walk)
    assert v["walk_drt_positive"] is True and abs(v["walk_D_rt"] - 2e-4) < 1e-12


def _parser():
    from postproc import network_cli

    p = argparse.ArgumentParser()
    network_cli.add_parser(p.add_subparsers(dest="command"))
    return p


def test_cli_bad_input(tmp_path):
    p = _parser()
    a = p.parse_args(["forces", str(tmp_path), "--out", str(tmp_path / "o"), "--bin-width", "0"])
    with pytest.raises(ValueError, match="bin_width"):
        a.func(a)
    a = p.parse_args(["forces", str(tmp_path), "--out", str(tmp_path / "o"), "--acf-threshold", "1.5"])
    with pytest.raises(ValueError, match="acf_threshold"):
        a.func(a)


@pytest.mark.lammps
def test_real_run_sign_convention_and_cli(tiny_run, tmp_path):
    """On a real LAMMPS run: dx = x_i - x_j, force on i parallel to dx (repulsive), and the CLI's tables."""
    import warnings

    import MDAnalysis as mda
    import yaml

    cfg = yaml.safe_load((tiny_run / "run.yaml").read_text())
    dump = C.read_contacts(str(tiny_run / "contacts.dump"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(str(tiny_run / "system.data"), str(tiny_run / "traj.dcd"), format="DCD",
                         topology_format="DATA", atom_style="id type diameter density x y z")
    pos = u.trajectory.timeseries(order="fac")[0]
    e = dump.entries[dump.entries["block"] == 0]
    assert dump.steps[0] == 0 and np.all(dump.steps % cfg["frame_every"] == 0)
    idx = {a: k for k, a in enumerate(u.atoms.ids)}
    pi = pos[[idx[a] for a in e["id_i"]]]
    pj = pos[[idx[a] for a in e["id_j"]]]
    np.testing.assert_allclose(e["dx"], pi[:, 0] - pj[:, 0], atol=1e-4)
    np.testing.assert_allclose(e["dy"], pi[:, 1] - pj[:, 1], atol=1e-4)
    f = e[["fx", "fy"]].to_numpy()
    d = e[["dx", "dy"]].to_numpy()
    cos = (f * d).sum(1) / np.linalg.norm(f, axis=1) / np.linalg.norm(d, axis=1)
    assert np.median(cos) > 0.999 and np.mean(cos > 0.99) > 0.98
    out = tmp_path / "forces"
    a = _parser().parse_args(["forces", str(tiny_run), "--out", str(out), "--n-boot", "20"])
    assert a.func(a) == 0
    info = json.loads((out / "forces.json").read_text())
    assert -90 < info["chain_angle"]["phi_mean_deg"] <= 90 and info["n_blocks"] == dump.n_blocks
    im = pd.read_csv(out / "image_angles.csv")
    assert len(im) == dump.n_blocks and im["phi_image_deg"].notna().all()
    tr = pd.read_csv(out / "chains_r.csv")
    assert list(tr.columns) == F.R_TABLE_COLUMNS


def test_the_pooled_chain_angle_leaves_out_the_ring_notch_bin():
    """A bin past the ring's tooth surface (grains in the notches, contacts set by the teeth: angle ~0 with the
    tightest CI) dominated the inverse-variance pool; annulus_gap keeps the pool inside the flowing annulus."""
    pm, ch, df = _verdict_tables(22.0, -1e-3, chain=40.0)
    ch.loc[ch.index[-1], ["phi_deg", "phi_lo", "phi_hi"]] = [0.0, -0.2, 0.2]  # the bin 7 < r < 8 d: the notches
    gap = chain_diffusion.annulus_gap(dict(wheel_radius=8.0, ring_radius=15.0, diameter=1.0))
    assert gap == 7.0 and chain_diffusion.annulus_gap(dict(wheel_radius=8.0)) is None
    pooled_all = chain_diffusion.chain_diffusion_verdict(pm, ch, df)["chain_deg"]
    inside = chain_diffusion.chain_diffusion_verdict(pm, ch, df, r_max=gap)
    assert pooled_all < 5.0  # the notch bin's weight is 625x any other's
    assert abs(inside["chain_deg"] - 40.0) < 1e-9 and inside["n_bins"] == 5
    assert chain_diffusion.annulus_gap(dict(wheel_radius=20.0, ring_radius=44.0, diameter=2.0)) == 12.0


def _check_wheel_torque(run):
    """The dump's forces on the wheel's teeth at production step 0 against torque_produce.dat's torque there."""
    import yaml

    cfg = yaml.safe_load((run / "run.yaml").read_text())
    rc = C.load_run_contacts(str(run))
    dump = C.read_contacts(str(run / "contacts.dump"))
    assert dump.meta["tangential"] and rc.meta["tangential"] and rc.table["block"].min() == 0
    e = dump.entries[dump.entries["block"] == 0]
    col = {a: k for k, a in enumerate(rc.ids)}
    i, j = (np.array([col[a] for a in e[c]]) for c in ("id_i", "id_j"))
    d = float(cfg["diameter"])
    x, y = rc.x[0] * d, rc.y[0] * d  # LAMMPS's torque is x fy - y fx about the box origin
    wheel = 3  # the tiny preset's wheel type (wall_types 3, 4: wheel, ring)
    on_i, on_j = rc.types[i] == wheel, rc.types[j] == wheel

    def torque(fx, fy):  # the force on j is minus the force on i
        return (np.sum(x[i[on_i]] * fy[on_i] - y[i[on_i]] * fx[on_i])
                - np.sum(x[j[on_j]] * fy[on_j] - y[j[on_j]] * fx[on_j]))

    want = float(np.loadtxt(run / "torque_produce.dat", comments="#")[0, 1])
    fx, fy, tx, ty = (e[c].to_numpy() for c in ("fx", "fy", "ftx", "fty"))
    assert on_i.sum() + on_j.sum() > 10
    assert torque(fx + tx, fy + ty) == pytest.approx(want, rel=1e-5)
    assert abs(torque(fx, fy) - want) > 0.1 * abs(want)


@pytest.mark.lammps
def test_contact_forces_with_their_tangential_part_give_the_wheels_torque(tiny_run):
    """The dump's forces on the wheel's teeth, normal (fx fy) plus tangential (p1 p2), sum to the torque LAMMPS
    reports at the same step (production step 0, in torque_produce.dat) to float precision; the normal part alone
    does not (friction carries much of it). The tiny preset's pair style: granular."""
    _check_wheel_torque(tiny_run)


@pytest.mark.lammps
def test_the_classic_pair_styles_tangential_forces_give_the_wheels_torque_too(tmp_path):
    """The same with gran/hooke/history (band's pair style), a tiny run with 20 s of production (~6 s)."""
    from inputs.build import write_run_dir
    from inputs.rundir import STAGES, RunDir
    from inputs.runner.stage import run_checked_stage
    from inputs.scene import Scene, load_config

    cfg = load_config("tiny")
    cfg["contact"]["pair_style"] = "classic"
    cfg["protocol"]["production_s"] = 20.0
    scene = Scene(cfg)
    write_run_dir(scene, tmp_path)
    for stage in STAGES:
        RunDir(tmp_path).write_timing(stage, run_checked_stage(scene, tmp_path, stage, echo=False))
    _check_wheel_torque(tmp_path)


def test_the_pooled_chain_angles_ci_covers_the_mean_when_bins_scatter_beyond_their_errors():
    """One packing's frozen structure sets each 1 d bin's chain angle apart from the run's mean by a few degrees,
    far beyond the bin's own CI (its contacts' time noise). 20 bins at 40 deg + N(0, 6 deg) offsets, each with a
    0.5 deg CI: the inverse-variance CI alone (+-0.11 deg) covers 40 deg in ~7% of draws; scaled by the Birge ratio
    and Student t it covers it at its 95% rate. Bins that agree within their errors keep the unscaled CI, a bin
    without an error does not count, and phi_min and D_rt (profiles in r) are not scaled."""
    rng = np.random.default_rng(5)
    r = np.arange(0.0, 22.0)
    pm = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, phi_min_deg=10.0, phi_min_lo=8.0, phi_min_hi=12.0))
    drt = np.where(r < 5, -3e-3, -1e-4)  # a profile: far apart against errors of 1e-4
    df = pd.DataFrame(dict(r_lo=r, r_hi=r + 1, D_rt=drt, D_rt_lo=drt - 1.96e-4, D_rt_hi=drt + 1.96e-4))
    covered, widths = [], []
    for _ in range(400):
        chain = 40.0 + rng.normal(0.0, 6.0, r.size) + rng.normal(0.0, 0.5 / 1.96, r.size)
        ch = pd.DataFrame(dict(r_mid=r + 0.5, phi_deg=chain, phi_lo=chain - 0.5, phi_hi=chain + 0.5))
        v = chain_diffusion.chain_diffusion_verdict(pm, ch, df, r_max=22.0)
        covered.append(v["chain_ci"][0] <= 40.0 <= v["chain_ci"][1])
        widths.append(v["chain_ci"][1] - v["chain_ci"][0])
    assert 0.92 <= np.mean(covered) <= 0.98
    assert np.median(widths) == pytest.approx(2 * 2.093 * 6.0 / np.sqrt(20), rel=0.15)  # t_{0.975, 19} = 2.093
    assert np.diff(v["D_rt_ci"])[0] == pytest.approx(2 * 1.96e-4 / np.sqrt(20))  # D_rt: inverse variance only
    ch = pd.DataFrame(dict(r_mid=r + 0.5, phi_deg=40.0, phi_lo=39.5, phi_hi=40.5))  # bins that agree exactly
    ch.loc[5, "phi_deg"] = 70.0
    ch.loc[5, ["phi_lo", "phi_hi"]] = np.nan  # no error: left out of the pool and of k
    lo, hi = chain_diffusion.chain_diffusion_verdict(pm, ch, df, r_max=22.0)["chain_ci"]
    assert hi - lo == pytest.approx(2 * 0.5 / np.sqrt(19)) and (lo + hi) / 2 == pytest.approx(40.0)
