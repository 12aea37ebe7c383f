"""Scene config: load a preset or a user config and validate it (the derived numbers: inputs.derived.Scene).

Lengths in mean diameters d (d = (d_S + d_L)/2 = 1 sim length unit), masses from a 2D
density per d^2, sim time in LAMMPS lj units; the paper's clock in seconds is reached
through the wheel's surface speed: t_paper = t_sim * V_sim / V_0, V_0 = 2 pi f R_i,paper.
"""
from __future__ import annotations

import copy
import json
import math
from importlib import resources
from pathlib import Path

import jsonschema
import yaml

from . import guards
from .derived import FLOW_TYPES, PAPER_WHEEL_RADIUS_D, RING_TYPE, WHEEL_TYPE, Scene
from .sceneerror import SceneError

PRESETS = ("tiny", "small", "band", "paper")




class LiggghtsError(SceneError):
    """A scene LIGGGHTS 3.8 cannot run as LAMMPS would, named by its field; raised before any run."""


def _schema() -> dict:
    return json.loads(resources.files("inputs").joinpath("scene.schema.json").read_text())


def preset_path(name: str) -> Path:
    """The YAML file of a built-in preset.

    Parameters
    ----------
    name : str
        One of PRESETS.

    Returns
    -------
    Path
        inputs/presets/<name>.yaml.

    Raises
    ------
    SceneError
        An unknown preset.
    """
    if name not in PRESETS:
        raise SceneError(f"preset = {name!r}: must be one of {', '.join(PRESETS)}")
    return Path(str(resources.files("inputs").joinpath("presets", f"{name}.yaml")))


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _describe(error: jsonschema.ValidationError, schema: dict) -> str:
    path = ".".join(str(p) for p in error.absolute_path) or "(top level)"
    sub = schema
    for p in error.absolute_path:
        sub = sub.get("properties", {}).get(str(p), {})
    bounds = []
    for key, word in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<")):
        if key in sub:
            bounds.append(f"{word} {sub[key]}")
    allowed = f"allowed: {' and '.join(bounds)}" if bounds else ""
    if "enum" in sub:
        allowed = f"allowed: one of {', '.join(map(str, sub['enum']))}"
    if error.validator == "additionalProperties":
        allowed = f"allowed keys: {', '.join(sorted(sub.get('properties', {})))}"
    what = sub.get("description", "")
    msg = f"{path}: {error.message}"
    if allowed:
        msg += f" ({allowed})"
    if what:
        msg += f" -- {what}"
    return msg


def validate(config: dict) -> dict:
    """Check a merged config against the schema and the cross-field rules (inputs.guards too).

    Parameters
    ----------
    config : dict
        A merged scene config; integral floats in its integer fields are made ints in place.

    Returns
    -------
    dict
        The same config, valid.

    Raises
    ------
    SceneError
        Naming the field: a value outside the schema, a cross-field rule broken (ring too close to the wheel,
        tooth gap wider than a small grain, ...), the wheel moving more than guards.MAX_WHEEL_STEP_D d per
        step or turning more than a quarter turn between frames; LiggghtsError for what LIGGGHTS cannot run.
    """
    schema = _schema()
    guards.check_values(config, schema)  # NaN/inf, integral floats, whole-string names: what the schema misses
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        raise SceneError("invalid scene config:\n  " + "\n  ".join(_describe(e, schema) for e in errors))
    g, gr, w = config["geometry"], config["grains"], config["walls"]
    if g["ring_radius"] < g["wheel_radius"] + 4.0:
        raise SceneError(
            f"geometry.ring_radius = {g['ring_radius']}: must be >= geometry.wheel_radius + 4 d "
            f"= {g['wheel_radius'] + 4.0} so that grains fit between wheel and ring")
    if not gr["small_diameter"] <= gr["large_diameter"]:
        raise SceneError(f"grains.small_diameter = {gr['small_diameter']}: must be <= grains.large_diameter = {gr['large_diameter']}")
    if w["tooth_gap"] > gr["small_diameter"] / (0.5 * (gr["small_diameter"] + gr["large_diameter"])):
        raise SceneError(
            f"walls.tooth_gap = {w['tooth_gap']}: must be <= the small grains' diameter "
            f"({2 * gr['small_diameter'] / (gr['small_diameter'] + gr['large_diameter']):.4g} d): a wider notch lets "
            "small grains slip behind the teeth (the paper: gaps comparable to the smaller particles)")
    if w["tooth_diameter"] >= g["wheel_radius"]:
        raise SceneError(f"walls.tooth_diameter = {w['tooth_diameter']}: must be < geometry.wheel_radius = {g['wheel_radius']}")
    c = config["contact"]
    if c["pair_style"] == "classic" and c["model"] != "hooke":
        raise SceneError("contact.pair_style = classic: needs contact.model = hooke (gran/hooke/history is linear)")
    if c["pair_style"] == "classic" and c["rolling_friction"] > 0:
        raise SceneError("contact.pair_style = classic: has no rolling resistance; use pair_style granular "
                         "or contact.rolling_friction = 0")
    check_engine(config)
    _check_base_law(config)
    return _check_wheel_motion(config)


def check_engine(config: dict, ranks: int | None = None) -> None:
    """The engine's limits: run.engine = liggghts runs hooke contacts on one rank (nothing to check for lammps).

    Parameters
    ----------
    config : dict
        A scene config (run.engine, run.ranks and contact.model are read).
    ranks : int, optional
        MPI ranks, replacing run.ranks (a command line's --ranks).

    Raises
    ------
    LiggghtsError
        Naming the field: contact.model is not hooke, or more than one rank.
    """
    if config["run"]["engine"] != "liggghts":
        return
    c = config["contact"]
    if c["model"] != "hooke":
        raise LiggghtsError(
            f"contact.model = {c['model']!r}: run.engine = liggghts supports hooke only; LIGGGHTS 3.8's "
            "hertz ties kt/kn to Poisson's ratio (3(1-nu)/(2-nu), 1..1.5) and its hertz/stiffness damps as "
            "sqrt(R delta), not as LAMMPS's hertz/mindlin/coeff_restitution; use contact.model = hooke or run.engine = lammps")
    if config["grains"].get("size_spread", 0.0) > 0:
        raise LiggghtsError(f"grains.size_spread = {config['grains']['size_spread']}: run.engine = liggghts grows "
                            "two diameters, one per species (its fix adapt has no per-grain scale); use "
                            "grains.size_spread = 0 or run.engine = lammps")
    if c.get("base_every", 1) > 1:
        raise LiggghtsError(f"contact.base_every = {c['base_every']}: run.engine = liggghts applies base friction "
                            "every step (LIGGGHTS 3.8's fix addforce has no every keyword); use contact.base_every = 1")
    if c.get("base_law", "regularised") == "static" and c["base_friction"] > 0:
        raise LiggghtsError("contact.base_law = 'static': run.engine = liggghts has the regularised base friction "
                            "only (LIGGGHTS 3.8 has no fix set to drag the anchors); use contact.base_law = "
                            "regularised or run.engine = lammps")
    n = config["run"]["ranks"] if ranks is None else ranks
    if n != 1:
        raise LiggghtsError(
            f"run.ranks = {n}: run.engine = liggghts runs on 1 rank here; Debian's liggghts is linked to OpenMPI "
            "and the project's launcher is the mpich wheel's mpirun; use run.ranks = 1 (or run.engine = lammps)")


MIN_STEPS_PER_BASE_PERIOD = 20  # the static base law's spring, period 2 pi sqrt(stick / (mu_b g)), in time steps
MAX_STICK_LENGTH = 0.01  # d, the schema's maximum of contact.base_stick_length


def _check_base_law(config: dict) -> None:
    """Rules of the static base law: applied every step (its anchors move each step), and its spring (period
    2 pi sqrt(base_stick_length / (mu_b g)) in sim time, the same for every grain) resolved by at least
    MIN_STEPS_PER_BASE_PERIOD time steps."""
    c = config["contact"]
    if c.get("base_law", "regularised") != "static" or not c["base_friction"] > 0:
        return
    if c.get("base_every", 1) != 1:
        raise SceneError(f"contact.base_every = {c['base_every']}: contact.base_law = 'static' drags its anchors "
                         "every step (allowed: base_every = 1)")
    stick, dt = c.get("base_stick_length", 1e-4), Scene(config).dt
    steps = 2 * math.pi * math.sqrt(stick / (c["base_friction"] * c["gravity"])) / dt
    if not steps >= MIN_STEPS_PER_BASE_PERIOD:
        need = stick * (MIN_STEPS_PER_BASE_PERIOD / steps) ** 2
        fix = (f"raise contact.base_stick_length to >= {need:.3g} d, or lower time.dt_over_tc"
               if need <= MAX_STICK_LENGTH else "lower time.dt_over_tc")
        raise SceneError(f"contact.base_stick_length = {stick:g}: the static base law's spring would have a period "
                         f"of {steps:.3g} time steps (allowed: >= {MIN_STEPS_PER_BASE_PERIOD}); {fix}")


def _check_wheel_motion(config: dict) -> dict:
    """Rules on derived numbers: the wheel moves wheel_speed * dt d per step (at most guards.MAX_WHEEL_STEP_D) and
    turns wheel_speed * frame_every * dt / wheel_radius rad between frames (at most a quarter turn)."""
    scene = Scene(config)
    step = config["drive"]["wheel_speed"] * scene.dt
    if not step <= guards.MAX_WHEEL_STEP_D:
        raise SceneError(f"drive.wheel_speed = {config['drive']['wheel_speed']} with time.dt_over_tc = "
                         f"{config['time']['dt_over_tc']} moves the wheel {step:.3g} d per time step (allowed: <= "
                         f"{guards.MAX_WHEEL_STEP_D} d): lower drive.wheel_speed or time.dt_over_tc, or raise contact.kn")
    turn = config["drive"]["wheel_speed"] * scene.frame_every * scene.dt / config["geometry"]["wheel_radius"]
    if not turn <= guards.MAX_WHEEL_TURN_PER_FRAME:
        raise SceneError(f"output.frame_dt_s = {config['output']['frame_dt_s']}: the wheel turns {turn:.3g} rad "
                         f"between frames (allowed: <= {guards.MAX_WHEEL_TURN_PER_FRAME:.3g}, a quarter turn): the "
                         "grains' angles would alias; lower output.frame_dt_s")
    c, every = config["contact"], config["contact"].get("base_every", 1)
    if c["base_friction"] > 0 and every > 1:  # below v_reg the drag is viscous: a kick scales a slow grain's speed
        kick = every * scene.dt * c["base_friction"] * c["gravity"] / (c["base_v_reg_over_wheel"] * config["drive"]["wheel_speed"])
        if not kick < 2:
            raise SceneError(f"contact.base_every = {every}: a kick every {every} steps multiplies a slow grain's speed by "
                             f"{1 - kick:.3g} (allowed: above -1, i.e. base_every < {2 * every / kick:.3g} here): unstable "
                             "below v_reg; lower contact.base_every, or raise contact.base_v_reg_over_wheel")
    return config


def parse_set(items: list[str] | None) -> dict:
    """`section.key=value` strings (values read as YAML scalars: numbers, names) as a nested overrides dict.

    Parameters
    ----------
    items : list of str or None
        The --set values (`name=VALUE` for the one top-level key).

    Returns
    -------
    dict
        {section: {key: value}} (and "name": value), in the config's units.

    Raises
    ------
    SceneError
        An item not of the form section.key=value, or a value that is not a single number or name.
    """
    out: dict = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        parts = key.strip().split(".")
        if sep and parts == ["name"]:  # the one top-level value
            parts = ["name", None]
        if not sep or len(parts) != 2 or not all(p is None or p.isidentifier() for p in parts):
            raise SceneError(f"--set {item!r}: must be section.key=value (or name=VALUE), e.g. drive.wheel_speed=0.1")
        try:
            value = guards.yaml_scalar(raw)
        except yaml.YAMLError:  # e.g. an unclosed bracket: still one line naming the field
            raise SceneError(f"--set {item!r}: the value must be a single number or name") from None
        if isinstance(value, (dict, list)):
            raise SceneError(f"--set {item!r}: the value must be a single number or name")
        if parts[1] is None:
            out["name"] = value
            continue
        out.setdefault(parts[0], {})[parts[1]] = value
    return out


def load_config(preset: str | None = None, config_path: str | Path | None = None, overrides: dict | None = None) -> dict:
    """Merge preset <- config file (its `base` key names the preset) <- overrides, then validate.

    Parameters
    ----------
    preset : str, optional
        A built-in preset (default: the config file's `base`, else tiny).
    config_path : str or Path, optional
        A YAML scene config whose keys override the preset's.
    overrides : dict, optional
        Nested overrides applied last (parse_set).

    Returns
    -------
    dict
        The validated config (validate).

    Raises
    ------
    FileNotFoundError
        config_path does not exist.
    SceneError
        The file is not a mapping, or the merged config is invalid.
    """
    user = {}
    if config_path is not None:
        path = Path(config_path)
        if not path.is_file():
            raise FileNotFoundError(f"config file {path} does not exist")
        user = guards.read_yaml(path) or {}
        if not isinstance(user, dict):
            raise SceneError(f"{path}: a scene config must be a mapping of sections, got {type(user).__name__}")
    base_name = preset or user.get("base") or "tiny"
    base = yaml.safe_load(preset_path(base_name).read_text())
    config = _merge(base, user)
    if overrides:
        config = _merge(config, overrides)
    config.pop("base", None)
    return validate(config)


__all__ = ["FLOW_TYPES", "PAPER_WHEEL_RADIUS_D", "PRESETS", "RING_TYPE", "WHEEL_TYPE", "LiggghtsError", "Scene",
           "SceneError", "check_engine", "load_config", "parse_set", "preset_path", "validate"]
