"""Scene configs: presets validate, bad values are rejected naming the field and its range, nothing injects commands."""
import math

import pytest
import yaml

from inputs.deckvalues import checked as _checked
from inputs.render import render_decks
from inputs.scene import PRESETS, Scene, SceneError, load_config


@pytest.mark.parametrize("name", PRESETS)
def test_presets_validate_and_build_exact_ratio(name):
    scene = Scene(load_config(name))
    assert scene.n_small == 3 * scene.n_large  # exact 3 small : 1 large
    assert abs(scene.area_fraction - scene.config["grains"]["area_fraction"]) < 0.005
    assert abs(scene.d_small / scene.d_large - 0.42 / 0.50) < 1e-12
    assert abs((scene.d_small + scene.d_large) / 2 - 1.0) < 1e-12  # lengths in mean diameters


def test_clock_maps_wheel_speed_to_paper_v0():
    scene = Scene(load_config("tiny"))
    assert scene.paper_v0 == pytest.approx(0.28, abs=0.001)  # V_0 = 0.28 d/s at 1 mHz (paper III.A)
    # one frame interval of sim time, mapped to paper seconds, is frame_dt
    assert scene.frame_every * scene.dt * scene.paper_seconds_per_sim_time == pytest.approx(scene.frame_dt)
    assert scene.frame_dt == pytest.approx(scene.config["output"]["frame_dt_s"], rel=1e-3)


def _write(tmp_path, cfg):
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


@pytest.mark.parametrize("cfg, field, hint", [
    ({"grains": {"area_fraction": 0.95}}, "grains.area_fraction", "<= 0.9"),
    ({"contact": {"kn": -5.0}}, "contact.kn", ">= 10"),
    ({"contact": {"restitution": 1.5}}, "contact.restitution", "<= 1.0"),
    ({"time": {"dt_over_tc": 0.5}}, "time.dt_over_tc", "<= 0.2"),
    ({"contact": {"model": "tsuji"}}, "contact.model", "one of hooke, hertz"),
    ({"geometry": {"ring_radius": 10.0}}, "geometry.ring_radius", "wheel_radius + 4"),
    ({"grains": {"colour": "red"}}, "grains", "allowed keys"),
    ({"protocol": {"seed": 0}}, "protocol.seed", ">= 1"),
    ({"run": {"ranks": 0}}, "run.ranks", ">= 1"),
    ({"contact": {"base_v_reg_over_wheel": 0.0}}, "contact.base_v_reg_over_wheel", ">= 1e-05"),
])
def test_bad_configs_name_field_and_range(tmp_path, cfg, field, hint):
    with pytest.raises(SceneError) as err:
        load_config("tiny", config_path=_write(tmp_path, cfg))
    assert field in str(err.value) and hint in str(err.value)


@pytest.mark.parametrize("cfg", [
    {"name": "tiny\nshell rm -rf /"},
    {"contact": {"model": "hooke 1 1\nshell touch /tmp/pwned"}},
    {"contact": {"kn": "1000\nshell touch /tmp/pwned"}},
    {"drive": {"wheel_speed": "0.1 # ${x}"}},
])
def test_injection_attempts_are_rejected(tmp_path, cfg):
    with pytest.raises(SceneError):
        load_config("tiny", config_path=_write(tmp_path, cfg))


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("revolutions,chunk", [(0.25, None), (0.5, None), (0.75, None), (1.0, None), (0.3, None),
                                               (0.62, None), (0.02, 0.01)])
def test_the_shear_minimum_is_the_asked_revolutions_in_whole_chunks(name, revolutions, chunk):
    """shear_min_steps is the fewest whole chunks spanning protocol.shear_revolutions (a chunk's steps rounded down
    to tens once made 2 chunks fall 7 steps short of 0.5 revolutions, so band sheared 1.25 for 1.0; tiny with
    0.01-revolution chunks is 0.48 steps per chunk above a multiple of ten, a case rounding the step count first
    gets wrong)."""
    protocol = {"shear_revolutions": revolutions, "max_shear_revolutions": max(revolutions, 1.0)}
    if chunk is not None:
        protocol["steady_chunk_revolutions"] = chunk
    sc = Scene(load_config(name, overrides={"protocol": protocol}))
    chunks = math.ceil(revolutions / sc.config["protocol"]["steady_chunk_revolutions"] - 1e-9)
    assert sc.shear_min_steps == chunks * sc.steady_chunk_steps  # whole chunks, none beyond the asked revolutions
    assert sc.steady_chunk_steps * sc.dt >= sc.config["protocol"]["steady_chunk_revolutions"] * sc.wheel_period
    # five trace rows of whole tens fill a chunk: a deck starting at a chunk boundary loses no trace row
    assert sc.trace_steps * 5 == sc.steady_chunk_steps and sc.trace_steps % 10 == 0


def test_deck_values_refuse_free_text():
    with pytest.raises(ValueError, match="contact_model"):
        _checked({"contact_model": "hooke\nshell ls"})
    with pytest.raises(ValueError, match="not finite"):
        _checked({"kn": float("nan")})


def test_rendered_decks_hold_only_the_scene_numbers():
    scene = Scene(load_config("tiny"))
    decks = render_decks(scene)
    assert "shell" not in "".join(decks.values())
    assert f"create_atoms    1 random {scene.n_flow} " in decks["prepare"]
    assert "wheel move rotate" in decks["shear"] and "units box" in decks["shear"]
    assert "coeff_restitution" in decks["prepare"] and "tsuji" not in decks["prepare"]
    assert "wall/gran" not in "".join(decks.values())  # it injects energy at grazing impacts in this LAMMPS


def test_classic_fast_path_and_hertz_render():
    classic = Scene(load_config("tiny", overrides={"contact": {"pair_style": "classic"}}))
    deck = render_decks(classic)["shear"]
    assert "pair_style      gran/hooke/history" in deck
    hertz = Scene(load_config("tiny", overrides={"contact": {"model": "hertz", "kn": 200000.0}}))
    assert "hertz 200000.0" in render_decks(hertz)["shear"]
    with pytest.raises(ValueError, match="pair_style = classic"):
        render_decks(Scene(load_config("tiny", overrides={"contact": {"model": "hertz", "pair_style": "classic"}})))


def test_base_friction_only_when_asked():
    assert "addforce" not in render_decks(Scene(load_config("tiny")))["shear"]
    on = render_decks(Scene(load_config("tiny", overrides={"contact": {"base_friction": 0.3}})))["shear"]
    assert "fix             base flow addforce" in on
    # the regularisation speed reaches the deck as a number: v_reg = base_v_reg_over_wheel * wheel_speed
    sc = Scene(load_config("tiny", overrides={"contact": {"base_friction": 0.3, "base_v_reg_over_wheel": 0.001}}))
    v_reg = 0.001 * sc.config["drive"]["wheel_speed"]
    assert f"+{v_reg * v_reg}" in render_decks(sc)["shear"].replace(" ", "")


def test_set_overrides_are_validated():
    from inputs.scene import parse_set
    cfg = load_config("tiny", overrides=parse_set(["drive.wheel_speed=0.075", "protocol.seed=7"]))
    assert cfg["drive"]["wheel_speed"] == 0.075 and cfg["protocol"]["seed"] == 7
    with pytest.raises(SceneError, match="drive.wheel_speed"):
        load_config("tiny", overrides=parse_set(["drive.wheel_speed=fast"]))
    with pytest.raises(SceneError, match="section.key=value"):
        parse_set(["wheel_speed"])
    with pytest.raises(SceneError, match="section.key=value"):
        parse_set(["drive.wheel_speed.x=1"])
    with pytest.raises(SceneError, match="drive.wheel_speed.*single number or name"):
        parse_set(["drive.wheel_speed=[1"])  # not YAML at all: a SceneError, not a parser traceback


def test_readme_states_each_presets_physics():
    """The README's "Physics per preset" table is what the presets turn on."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = text.split("## Physics per preset", 1)[1].split("\n## ", 1)[0]
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in section.splitlines()
            if line.startswith("|") and not re.match(r"\|\s*-", line)]
    header, body = rows[0], rows[1:]
    presets = header[1:5]
    assert presets == ["tiny", "small", "band", "paper"]
    table = {r[0]: dict(zip(presets, r[1:5])) for r in body}
    for name in presets:
        stated = {k: v[name] for k, v in table.items()}
        assert stated == Scene(load_config(name)).physics(), name


def test_run_directory_contract_per_engine(tmp_path):
    from inputs.build import write_run_dir
    from inputs.rundir import RunDir, stage_outputs

    lmp = RunDir(write_run_dir(Scene(load_config("tiny")), tmp_path / "l"))
    lig = RunDir(write_run_dir(Scene(load_config("tiny", overrides={"run": {"engine": "liggghts"}})), tmp_path / "g"))
    assert (lmp.engine, lmp.trajectory.name, lmp.partial_trajectory.name) == ("lammps", "traj.dcd", "traj.partial.dcd")
    assert (lig.engine, lig.trajectory.name, lig.partial_trajectory.name) == ("liggghts", "traj.dump", "traj.partial.dump")
    assert lmp.run_info()["trajectory"] == lmp.trajectory.name and lig.run_info()["trajectory"] == lig.trajectory.name
    assert lig.stage_outputs()["produce"] == ("traj.dump", "produced.restart") == stage_outputs("liggghts")["produce"]
    assert lmp.scene()["config"]["run"]["engine"] == "lammps" and lmp.config() == lmp.scene()["config"]
    assert lmp.timing("shear") is None and lmp.timings() == {}
    lmp.write_timing("shear", {"stage": "shear", "wall_s": 1.5})
    assert lmp.timing("shear") == {"stage": "shear", "wall_s": 1.5} and list(lmp.timings()) == ["shear"]
    assert (lmp.path / "timing.shear.json").read_text() == '{\n  "stage": "shear",\n  "wall_s": 1.5\n}\n'
    with pytest.raises(FileNotFoundError, match=r"scene\.json does not exist"):
        RunDir(tmp_path / "none").scene()
    with pytest.raises(FileNotFoundError, match=r"run\.yaml does not exist"):
        RunDir(tmp_path / "none").run_info()
    assert RunDir(tmp_path / "none").engine_or_none() is None
    with pytest.raises(ValueError, match="run.engine = 'lmp'"):
        stage_outputs("lmp")


def test_couette_run_refuses_before_any_engine_starts(tmp_path, capsys):
    """No scene.json, or a stage whose outputs exist without --force: one clear line, exit 2, nothing touched."""
    from postproc.cli import main

    assert main(["run", str(tmp_path / "nothing")]) == 2
    assert "scene.json does not exist; render the scene first" in capsys.readouterr().err
    assert main(["render", "--preset", "tiny", "--out", str(tmp_path / "r")]) == 0
    assert main(["render", "--preset", "tiny", "--out", str(tmp_path / "r")]) == 2  # decks exist: --force
    assert "already holds decks" in capsys.readouterr().err
    for name in ("prepared.restart", "system.data"):
        (tmp_path / "r" / name).write_text("kept\n")
    assert main(["run", str(tmp_path / "r"), "--stage", "prepare"]) == 2
    assert "stage prepare already wrote prepared.restart, system.data; pass --force" in capsys.readouterr().err
    assert (tmp_path / "r" / "system.data").read_text() == "kept\n" and not (tmp_path / "r" / "log.prepare.lammps").exists()
    assert main(["render", "--preset", "tiny", "--set", "run.engine=liggghts", "--ranks", "2",
                 "--out", str(tmp_path / "g")]) == 2
    assert "run.ranks = 2" in capsys.readouterr().err and not (tmp_path / "g").exists()


def test_a_run_rendered_before_a_key_existed_still_validates(tmp_path):
    """scene.json of a run rendered before contact.base_v_reg_over_wheel existed: RunDir.config() fills in the
    value that run was rendered with (0.01), so the config validates and re-renders the same deck."""
    import json

    from inputs.build import write_run_dir
    from inputs.rundir import RunDir
    from inputs.scene import validate

    scene = Scene(load_config("tiny", overrides={"contact": {"base_friction": 0.3}}))
    write_run_dir(scene, tmp_path / "old")
    f = tmp_path / "old" / "scene.json"
    data = json.loads(f.read_text())
    del data["config"]["contact"]["base_v_reg_over_wheel"]
    f.write_text(json.dumps(data))
    with pytest.raises(SceneError, match="base_v_reg_over_wheel"):
        validate(json.loads(f.read_text())["config"])
    cfg = validate(RunDir(tmp_path / "old").config())
    assert cfg["contact"]["base_v_reg_over_wheel"] == 0.01
    assert render_decks(Scene(cfg)) == render_decks(scene)
