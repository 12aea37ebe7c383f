"""contact.base_law = static: base friction that holds a resting grain (a spring to an anchor, capped at mu_b m g,
the anchor dragged along past the stick length), checked in real LAMMPS on free disks."""
import math
import re
import subprocess

import pytest

from inputs.render import render_decks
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
        assert "set             group flow d_bslip v_basenew d_bax v_basex d_bay v_basey\n" in deck  # new anchors
        assert ("fix             baseslip flow set 1 0 group flow d_bslip v_baseslip d_bax v_basenax d_bay v_basenay"
                "\n") in deck  # the slip first, then the anchors from it
        assert "variable        basetx atom 3000.0*(x-d_bax)+109.545*vx\n" in deck  # w^2 = mu_b g / stick, 2 w
        assert f">{MU_G ** 2:g},{MU_G}/sqrt(" in deck and "vx/sqrt" not in deck  # the cap, mu_b g
    wider = decks(base_law="static", base_stick_length=5e-4)["produce"]
    assert "variable        basetx atom 600.0*(x-d_bax)+48.9898*vx\n" in wider


def test_a_static_prepare_writes_a_data_file_without_the_anchors():
    """write_data ... nofix under the static law: MDAnalysis's DATA parser does not know a fix's section."""
    assert "write_data      system.data nofix" in decks(base_law="static")["prepare"]
    assert "write_data      system.data\n" in decks()["prepare"]


def test_a_static_law_it_cannot_run_is_refused_by_name():
    with pytest.raises(SceneError, match=r"contact\.base_stick_length = 1e-06: .* period of 4\.41 time steps "
                                         r"\(allowed: >= 20\); raise contact\.base_stick_length to >= 2\.06e-05 d"):
        load_config("band", overrides={"contact": {"base_law": "static", "base_stick_length": 1e-6}})
    with pytest.raises(SceneError, match=r"contact\.base_stick_length: 0\.1 is greater than the maximum of 0\.01"):
        load_config("band", overrides={"contact": {"base_law": "static", "base_stick_length": 0.1}})
    with pytest.raises(SceneError, match=r"period of .* \(allowed: >= 20\); lower time\.dt_over_tc$"):
        load_config("band", overrides={"contact": {"base_law": "static", "base_stick_length": 0.01, "gravity": 1e5}})
    with pytest.raises(SceneError, match=r"contact\.base_every = 2: contact\.base_law = 'static'"):
        load_config("band", overrides={"contact": {"base_law": "static", "base_every": 2}})
    with pytest.raises(SceneError, match=r"contact\.base_law: 'kinetic' is not one of \['regularised', 'static'\]"):
        load_config("band", overrides={"contact": {"base_law": "kinetic"}})
    with pytest.raises(LiggghtsError, match=r"contact\.base_law = 'static': run\.engine = liggghts"):
        load_config("band", overrides={"contact": {"base_law": "static"}, "run": {"engine": "liggghts", "ranks": 1}})
    load_config("band", overrides={"contact": {"base_law": "static", "base_friction": 0.0, "base_every": 2}})  # off


def _base_block(deck: str) -> str:
    """The static law's lines of a rendered deck (anchors, force, slip), in order."""
    return "\n".join(line for line in deck.splitlines()
                     if line.startswith(("variable        base", "fix             base", "set             group flow d_bslip")))


def _lmp(d, text, ranks=1):
    """Run a LAMMPS script in d on `ranks` ranks; the rows of its final.txt dump."""
    from inputs.runner.launch import lammps_command

    d.mkdir(parents=True, exist_ok=True)
    (d / "in.disks.lmp").write_text(text)
    out = subprocess.run(lammps_command(ranks) + ["-in", "in.disks.lmp", "-log", "none", "-nocite"], cwd=d,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    return [[float(x) for x in line.split()] for line in (d / "final.txt").read_text().splitlines()[9:]]


HEAD = """units lj
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
"""
FLOW = """group flow type 1
pair_style zero 1.0
pair_coeff * *
fix integrate flow nve/sphere disc
fix plane all enforce2d
"""
TAIL = "write_dump flow custom final.txt id x y vx vy d_bax d_bay modify sort id format float %.17g\n"


def _disks(d, push, v0, steps, start=None, ranks=1):
    """Free disks (no contacts) on the base with band's static base law, disk i starting at start[i] (default
    (0, 5i)), pushed by push[i] x mu_b m g (a constant force, an (x, y) pair) from velocity v0[i], for `steps`
    (then written to disks.restart in d): per disk its displacement, velocity and stretch (grain minus anchor),
    and dt."""
    deck = decks(base_law="static")["produce"]
    dt = float(re.search(r"^timestep\s+(\S+)", deck, re.M).group(1))
    start = start or [(0.0, 5.0 * i) for i in range(len(push))]
    atoms = "\n".join(f"create_atoms 1 single {x} {y} 0" for x, y in start)
    vel = "\n".join(f"set atom {i + 1} vx {v[0]} vy {v[1]}" for i, v in enumerate(v0))
    px = "+".join(f"(id=={i + 1})*{p[0]}" for i, p in enumerate(push))
    py = "+".join(f"(id=={i + 1})*{p[1]}" for i, p in enumerate(push))
    text = f"""{HEAD}region box block -50 50 -50 50 -0.5 0.5
create_box 1 box
{atoms}
set type 1 diameter 0.42
set type 1 density 1.0
{FLOW}{vel}
variable pushx atom ({px})*{MU_G}*mass
variable pushy atom ({py})*{MU_G}*mass
fix push flow addforce v_pushx v_pushy 0.0
{_base_block(deck)}
timestep {dt}
run {steps}
write_restart disks.restart
{TAIL}"""
    rows = _lmp(d, text, ranks)
    return [dict(dx=r[1] - s[0], dy=r[2] - s[1], vx=r[3], vy=r[4], sx=r[1] - r[5], sy=r[2] - r[6])
            for r, s in zip(rows, start)], dt


@pytest.mark.lammps
def test_a_resting_grain_holds_below_the_cap_and_slides_above_it(tmp_path):
    """Pushed by 0.9 mu_b m g a disk comes to rest 0.9 stick lengths from where it was (the regularised law lets it
    creep); by 1.5, it accelerates at 0.5 mu_b g along the push, its anchor the stick length behind; a moving disk
    decelerates at mu_b g whatever its speed, stops, and recoils onto its anchor, one stick length back."""
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    steps = 200
    (held, slid, coasting, stopped), dt = _disks(tmp_path, [(0.9 * c, 0.9 * s), (1.5 * c, 1.5 * s), (0, 0), (0, 0)],
                                                 [(0, 0), (0, 0), (0.3, 0), (0.05, 0)], steps)
    t = steps * dt
    half = _disks(tmp_path / "half", [(1.5 * c, 1.5 * s)], [(0, 0)], steps // 2)[0][0]  # the slide's second half:
    accel = (slid["vx"] - half["vx"]) / (0.5 * t), (slid["vy"] - half["vy"]) / (0.5 * t)  # past the start's sticking
    assert math.hypot(held["dx"], held["dy"]) == pytest.approx(0.9 * STICK, rel=1e-3)  # the spring's rest point
    assert math.hypot(held["vx"], held["vy"]) < 1e-8  # critically damped: at rest
    assert accel[0] == pytest.approx(0.5 * MU_G * c, rel=1e-5) and accel[1] == pytest.approx(0.5 * MU_G * s, rel=1e-5)
    assert math.hypot(slid["sx"], slid["sy"]) == pytest.approx(STICK, rel=1e-6)  # the anchor trails by the stick
    assert math.degrees(math.atan2(slid["sy"], slid["sx"])) == pytest.approx(30.0, abs=0.01)  # behind, along the push
    assert coasting["vx"] == pytest.approx(0.3 - MU_G * t, rel=2e-3)  # Coulomb's mu_b g
    # stopped where Coulomb friction stops it (v0^2 / 2 mu_b g), less the recoil onto its anchor (the stick)
    assert abs(stopped["vx"]) < 1e-8
    assert stopped["dx"] == pytest.approx(0.05 ** 2 / (2 * MU_G) - STICK, abs=0.01 * STICK)


@pytest.mark.lammps
def test_anchors_cross_ranks_and_come_back_from_a_restart(tmp_path):
    """Disks sliding across the boundary between 2 ranks end exactly as on 1 (the anchors travel with their
    grains); a disk held 0.9 stick lengths out, restarted without its push, springs back onto the anchor the
    restart carried, not onto one laid afresh under it."""
    start = [(-0.5, 0.0), (0.5, 3.0), (-0.2, -3.0)]
    push, v0 = [(1.5, 0), (-1.5, 0), (0.9, 0)], [(1.0, 0), (-1.0, 0), (0, 0)]
    one = _disks(tmp_path / "one", push, v0, 400, start=start)[0]
    two = _disks(tmp_path / "two", push, v0, 400, start=start, ranks=2)[0]
    assert one[0]["dx"] > 0.5 and one[1]["dx"] < -0.5  # they crossed x = 0
    for a, b in zip(one, two):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12)
    assert one[2]["dx"] == pytest.approx(0.9 * STICK, rel=1e-3)
    deck = decks(base_law="static")["produce"]
    dt = re.search(r"^timestep\s+(\S+)", deck, re.M).group(1)
    again = _lmp(tmp_path / "one", f"{HEAD}read_restart disks.restart\n{FLOW}{_base_block(deck)}\ntimestep {dt}\n"
                                   f"run 200\n{TAIL}")
    assert abs(again[2][1] - start[2][0]) < 0.01 * STICK  # back where it started: its anchor came through


@pytest.mark.lammps
def test_the_static_law_runs_a_production_from_a_restart_on_two_ranks(tiny_run, tmp_path):
    """tiny's steady state (regularised law, no anchors in its restart) produced 20 paper s under the static law
    with base friction 0.3 on 2 ranks: the scene's own decks run, no grain is lost (the runner's check), and the
    flow next to the wheel still turns with it while the outer quarter barely moves."""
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


def test_the_plan_prices_the_static_law_at_its_measured_cost():
    from inputs.throughput import BASE_FRICTION_COST, BASE_STATIC_RATIO, base_friction_factor

    static = load_config("band", overrides={"contact": {"base_law": "static"}})
    assert base_friction_factor(static) == pytest.approx(1 + BASE_FRICTION_COST * BASE_STATIC_RATIO)
    assert base_friction_factor(load_config("band")) == pytest.approx(1 + BASE_FRICTION_COST)
    assert base_friction_factor(load_config("band", overrides={"contact": {"base_law": "static", "base_friction": 0.0}})) == 1.0
