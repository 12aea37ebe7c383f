"""contact.base_law = static: base friction that holds a resting grain (a spring to an anchor, capped at mu_b m g,
the anchor dragged along at the cap), checked in real LAMMPS on free disks."""
import math
import re
import subprocess

import pytest

from inputs.render import render_decks
from inputs.runner.launch import engine_binary
from inputs.scene import LiggghtsError, Scene, SceneError, load_config

MU_G = 0.3  # band: base friction 0.3, gravity 1 (d per sim time^2)
STICK = 1e-4  # d, the default stick length


def decks(**contact):
    return render_decks(Scene(load_config("band", overrides={"contact": contact})))


def test_the_regularised_law_is_the_default_and_static_renders_its_anchors():
    default, regularised, static = decks(), decks(base_law="regularised"), decks(base_law="static")
    assert default == regularised  # absent means regularised: the decks of every earlier run
    for stage in ("shear", "produce"):
        assert "vx/sqrt(vx*vx+vy*vy+" in default[stage] and "d_bax" not in default[stage]
        deck = static[stage]
        assert "fix             baseanchor all property/atom d_bax d_bay d_bslip\n" in deck
        assert "set             group flow d_bax v_basex d_bay v_basey\n" in deck  # anchors start under the grains
        assert ("fix             baseslip flow set 1 0 group flow d_bslip v_baseslip d_bax v_basenax d_bay v_basenay"
                "\n") in deck  # the slip first, then the anchors from it
        assert "variable        basetx atom 3000.0*(x-d_bax)+109.545*vx\n" in deck  # w^2 = mu_b g / stick, 2 w
        assert f">{MU_G ** 2:g},{MU_G}/sqrt(" in deck and "vx/sqrt" not in deck  # the cap, mu_b g
    assert "0.0005" in decks(base_law="static", base_stick_length=5e-4)["produce"]


def test_a_static_law_it_cannot_run_is_refused_by_name():
    with pytest.raises(SceneError, match=r"contact\.base_stick_length = 1e-06: .* period of 4\.41 time steps "
                                         r"\(allowed: >= 20\); raise contact\.base_stick_length to >= 2\.06e-05 d"):
        load_config("band", overrides={"contact": {"base_law": "static", "base_stick_length": 1e-6}})
    with pytest.raises(SceneError, match=r"contact\.base_stick_length: 0\.1 is greater than the maximum of 0\.01"):
        load_config("band", overrides={"contact": {"base_law": "static", "base_stick_length": 0.1}})
    with pytest.raises(SceneError, match=r"contact\.base_every = 2: contact\.base_law = 'static'"):
        load_config("band", overrides={"contact": {"base_law": "static", "base_every": 2}})
    with pytest.raises(SceneError, match=r"contact\.base_law: 'kinetic' is not one of \['regularised', 'static'\]"):
        load_config("band", overrides={"contact": {"base_law": "kinetic"}})
    with pytest.raises(LiggghtsError, match=r"contact\.base_law = 'static': run\.engine = liggghts"):
        load_config("band", overrides={"contact": {"base_law": "static"}, "run": {"engine": "liggghts", "ranks": 1}})
    load_config("band", overrides={"contact": {"base_law": "static", "base_friction": 0.0, "base_every": 2}})  # off


def _disks(tmp_path, push, v0, steps):
    """Free disks (no contacts) on the base with band's static base law, disk i pushed by push[i] x mu_b m g
    (a constant force, an (x, y) pair) from velocity v0[i]: positions, velocities and anchors after `steps`."""
    deck = decks(base_law="static")["produce"]
    base = "\n".join(line for line in deck.splitlines()
                     if line.startswith(("variable        base", "fix             base", "set             group flow d_bax")))
    dt = float(re.search(r"^timestep\s+(\S+)", deck, re.M).group(1))
    n = len(push)
    atoms = "\n".join(f"create_atoms 1 single 0 {5 * i} 0" for i in range(n))
    vel = "\n".join(f"set atom {i + 1} vx {v[0]} vy {v[1]}" for i, v in enumerate(v0))
    px = "+".join(f"(id=={i + 1})*{p[0]}" for i, p in enumerate(push))
    py = "+".join(f"(id=={i + 1})*{p[1]}" for i, p in enumerate(push))
    text = f"""units lj
dimension 2
atom_style sphere
boundary p p p
region box block -50 50 -50 50 -0.5 0.5
create_box 1 box
{atoms}
set type 1 diameter 0.42
set type 1 density 1.0
group flow type 1
pair_style zero 1.0
pair_coeff * *
comm_modify vel yes
fix integrate flow nve/sphere disc
fix plane all enforce2d
{vel}
variable pushx atom ({px})*{MU_G}*mass
variable pushy atom ({py})*{MU_G}*mass
fix push flow addforce v_pushx v_pushy 0.0
{base}
timestep {dt}
run {steps}
write_dump flow custom final.txt id x y vx vy d_bax d_bay modify sort id format float %.17g
"""
    d = tmp_path / "disks"
    d.mkdir(parents=True)
    (d / "in.disks.lmp").write_text(text)
    out = subprocess.run([engine_binary(), "-in", "in.disks.lmp", "-log", "none", "-nocite"], cwd=d,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    rows = [[float(x) for x in line.split()] for line in (d / "final.txt").read_text().splitlines()[9:]]
    start = [(0.0, 5.0 * i) for i in range(n)]
    return [dict(dx=r[1] - s[0], dy=r[2] - s[1], vx=r[3], vy=r[4], sx=r[1] - r[5], sy=r[2] - r[6])
            for r, s in zip(rows, start)], dt


@pytest.mark.lammps
def test_a_resting_grain_holds_below_the_cap_and_slides_above_it(tmp_path):
    """Pushed by 0.8 mu_b m g a disk comes to rest 0.8 stick lengths from where it was (the regularised law lets it
    creep; a step push above 1 / (1 + e^-2) = 0.88 mu_b m g slips a little, as the critically damped spring
    overshoots the push by up to e^-2 on its way to rest); above it, it accelerates at (push - 1) mu_b g along the push, its anchor the stick length
    behind; a moving disk decelerates at mu_b g whatever its speed, stops, and stays stopped (after a recoil of at
    most the stick length onto its anchor)."""
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    steps = 200
    (held, slid, coasting, stopped), dt = _disks(tmp_path, [(0.8 * c, 0.8 * s), (1.5 * c, 1.5 * s), (0, 0), (0, 0)],
                                                 [(0, 0), (0, 0), (0.3, 0), (0.005, 0)], steps)
    t = steps * dt
    half = _disks(tmp_path / "half", [(1.5 * c, 1.5 * s)], [(0, 0)], steps // 2)[0][0]  # the slide's second half:
    accel = (slid["vx"] - half["vx"]) / (0.5 * t), (slid["vy"] - half["vy"]) / (0.5 * t)  # past the start's sticking
    assert math.hypot(held["dx"], held["dy"]) == pytest.approx(0.8 * STICK, rel=1e-3)  # the spring's rest point
    assert math.hypot(held["vx"], held["vy"]) < 1e-8  # critically damped: at rest
    assert accel[0] == pytest.approx(0.5 * MU_G * c, rel=1e-5) and accel[1] == pytest.approx(0.5 * MU_G * s, rel=1e-5)
    assert math.hypot(slid["sx"], slid["sy"]) == pytest.approx(STICK, rel=1e-6)  # the anchor trails by the stick
    assert math.degrees(math.atan2(slid["sy"], slid["sx"])) == pytest.approx(30.0, abs=0.01)  # behind, along the push
    assert coasting["vx"] == pytest.approx(0.3 - MU_G * t, rel=2e-3)  # Coulomb's mu_b g
    # stopped where Coulomb friction stops it (v0^2 / 2 mu_b g), less the recoil onto its anchor (at most the stick)
    assert abs(stopped["vx"]) < 1e-8 and abs(stopped["dx"] - 0.005 ** 2 / (2 * MU_G)) < 1.01 * STICK


@pytest.mark.lammps
def test_the_static_law_runs_a_production_from_a_restart_on_two_ranks(tiny_run, tmp_path):
    """tiny's steady state produced 20 paper s under the static law with base friction 0.3 on 2 ranks: the anchors
    (fix property/atom) start under their grains after read_restart and travel with them between ranks; no grain
    is lost and the flow next to the wheel still moves with it."""
    import shutil

    import numpy as np

    from inputs.build import write_run_dir
    from inputs.runner.stage import run_checked_stage
    from postproc.io import read_run_tracks

    scene = Scene(load_config("tiny", overrides={"contact": {"base_friction": 0.3, "base_law": "static"},
                                                 "protocol": {"production_s": 20}}))
    out = tmp_path / "static"
    write_run_dir(scene, out)
    for name in ("steady.restart", "system.data"):  # the shear's end state and the topology prepare wrote
        shutil.copy(tiny_run / name, out / name)
    run_checked_stage(scene, out, "produce", ranks=2, echo=False)
    assert "fix             baseslip flow set 1 0" in (out / "in.produce.lmp").read_text()
    tracks, _ = read_run_tracks(out)
    turned = np.unwrap(tracks.theta, axis=0)[-1] - tracks.theta[0]  # rad, per grain over the production
    near, far = tracks.r[0] < 1.0, tracks.r[0] > np.percentile(tracks.r[0], 75)
    assert turned[near].mean() > 10 * abs(turned[far].mean()) > 0  # sheared next to the wheel, not beyond
