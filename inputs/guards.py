"""Guards a scene must pass beyond its JSON schema, and a strict YAML reader for scene configs.

What the schema cannot say: NaN and infinities pass every bound (comparisons with NaN are false), an
integer written as a float (20000.0) passes `type: integer` but would render `run 20000.0`, Python's `$`
matches before a final newline so `name: "foo\\n"` passes the pattern, a time step that moves the
wheel a sizeable part of a diameter per step integrates nothing, and frames more than a quarter wheel turn
apart alias the grains' angles. PyYAML reads `1e9` as a string and keeps
the last of duplicate keys silently. Every refusal is a SceneError naming the field (or file and line).
Units: lengths in d, the wheel step in d per time step.
"""
from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import yaml

from .sceneerror import SceneError

MAX_WHEEL_STEP_D = 0.05  # the wheel's surface may move at most this many d per time step
MAX_WHEEL_TURN_PER_FRAME = math.pi / 2  # rad between trajectory frames; more and angles alias in the analysis
# the kinetic-energy guard samples every 200 contact times (2000 steps at t_c/10, the tiny preset's old thermo
# cadence): a runaway heating persists that long, while the transients of growth and of the wheel's start
# (legitimately fast grains) are shorter; sampling every 10 contact times halted those
HALT_CONTACT_TIMES = 200.0
RANKS_RANGE = (1, 4096)  # run.ranks and --ranks


def _error(msg: str) -> SceneError:
    return SceneError(msg)


def _walk(value, schema: dict, path: str):
    """Check one config value (and its children) against what its schema node means; returns the value,
    with integral floats in integer fields turned into ints."""
    if isinstance(value, dict):
        props = schema.get("properties", {}) if isinstance(schema, dict) else {}
        for key in list(value):
            value[key] = _walk(value[key], props.get(str(key), {}), f"{path}.{key}" if path else str(key))
        return value
    if isinstance(value, list):
        return [_walk(v, {}, f"{path}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        raise _error(f"{path} = {value}: must be a finite number (NaN and infinities are refused everywhere)")
    kind = schema.get("type") if isinstance(schema, dict) else None
    if kind == "integer" and isinstance(value, float):
        if not value.is_integer():
            raise _error(f"{path} = {value}: must be a whole number")
        return int(value)
    if isinstance(value, str) and isinstance(schema, dict) and "pattern" in schema:
        if re.fullmatch(schema["pattern"], value) is None:  # re.search's $ accepts a trailing newline
            raise _error(f"{path} = {value!r}: must match {schema['pattern']} as a whole (no newline or "
                         "other characters)")
    if isinstance(value, str) and any(ch in value for ch in "\n\r\x00"):
        raise _error(f"{path} = {value!r}: must not hold a newline or NUL")
    return value


def check_values(config, schema: dict) -> None:
    """Check a config before the schema: NaN/inf anywhere, names matching only up to a newline, integral floats.

    Integral floats in integer fields are turned into ints in place.

    Parameters
    ----------
    config : dict
        The merged scene config (anything else is left alone: the schema reports it).
    schema : dict
        The scene's JSON schema (scene.schema.json).

    Raises
    ------
    SceneError
        Naming the field: a non-finite number, a non-whole number in an integer field, a string that does not
        match its pattern as a whole, or one holding a newline or NUL.
    """
    if isinstance(config, dict):
        _walk(config, schema, "")


def halt_every(config: dict) -> int:
    """Steps between the kinetic-energy guard's checks: HALT_CONTACT_TIMES binary contact times.

    Fixed by the scene and independent of output.thermo_every.

    Parameters
    ----------
    config : dict
        A scene config (uses time.dt_over_tc).

    Returns
    -------
    int
        HALT_CONTACT_TIMES / time.dt_over_tc, rounded, in steps (at least 1).
    """
    return max(1, int(round(HALT_CONTACT_TIMES / config["time"]["dt_over_tc"])))


def ranks_arg(text: str) -> int:
    """argparse type for --ranks: an integer in RANKS_RANGE.

    Parameters
    ----------
    text : str
        The command-line value.

    Returns
    -------
    int
        MPI ranks.

    Raises
    ------
    argparse.ArgumentTypeError
        Not an integer, or outside RANKS_RANGE.
    """
    lo, hi = RANKS_RANGE
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--ranks {text!r}: must be an integer in {lo}..{hi}") from None
    if not lo <= n <= hi:
        raise argparse.ArgumentTypeError(f"--ranks {n}: must be in {lo}..{hi} (run.ranks range)")
    return n


# ---- strict YAML ----

_FLOAT_EXP = re.compile(r"^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


class StrictLoader(yaml.SafeLoader):
    """SafeLoader that reads YAML 1.2 exponents (1e9, 2.5E-3) as floats and refuses duplicate keys."""

    def construct_mapping(self, node, deep=False):
        """SafeLoader's mapping, refusing a key that appears twice.

        Parameters
        ----------
        node : yaml.MappingNode
            The mapping's node.
        deep : bool
            Construct nested objects at once (as SafeLoader.construct_mapping).

        Returns
        -------
        dict
            The mapping.

        Raises
        ------
        yaml.constructor.ConstructorError
            A duplicate key, naming the line of its first occurrence.
        """
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (first on line {seen[key] + 1})", key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_EXP, list("-+0123456789."))


def _yaml_problem(exc: yaml.YAMLError, text: str) -> tuple[int | None, str]:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    if mark is not None:
        return mark.line + 1, problem
    pos = getattr(exc, "position", None)  # ReaderError: a character YAML does not accept
    if pos is not None:
        return text.count("\n", 0, pos) + 1, f"unacceptable character {getattr(exc, 'character', '')!r}"
    return None, problem


def read_yaml(path: str | Path):
    """Parse a YAML file strictly (StrictLoader); any problem is one SceneError line 'FILE:LINE: problem'.

    Parameters
    ----------
    path : str or Path
        The YAML file (a scene config).

    Returns
    -------
    object
        The parsed document (a dict for a scene config; None for an empty file).

    Raises
    ------
    SceneError
        The file is not UTF-8 or not valid YAML, or holds a duplicate key.
    """
    path = Path(path)
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise _error(f"{path}:{line}: not UTF-8 text (undecodable byte at offset {exc.start}): is it a YAML file?") from None
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        line, problem = _yaml_problem(exc, text)
        where = f"{path}:{line}" if line else str(path)
        raise _error(f"{where}: not a valid scene YAML: {problem}") from None


def yaml_scalar(raw: str):
    """A --set value read like the config files (1e9 is a number).

    Parameters
    ----------
    raw : str
        The text after '=' of `--set section.key=value`.

    Returns
    -------
    object
        The YAML value (int, float, str, bool, None, or a list / dict the caller refuses).

    Raises
    ------
    yaml.YAMLError
        The text is not valid YAML.
    """
    return yaml.load(raw, Loader=StrictLoader)  # noqa: S506


# ---- render target ----

RUN_OUTPUTS = ("system.data", "prepared.restart", "steady.restart", "steady.rejected.restart", "traj.partial.dcd",
               "traj.dcd", "produced.restart", "produce.a.restart", "produce.b.restart", "contacts.dump",
               "torque_shear.dat", "torque_produce.dat", "shear.a.restart", "shear.b.restart", "log.shear.lammps")


def check_render_target(out: Path, config: dict, force: bool) -> None:
    """Refuse a render that would silently replace another scene.

    That is a render into a directory holding scene.json (without --force), or with --force over a different
    scene's run outputs, which would then sit beside the new scene's run.yaml (an analysis would read the old
    trajectory with the new geometry and clock).

    Parameters
    ----------
    out : Path
        The run directory to render into.
    config : dict
        The new scene's validated config.
    force : bool
        --force: overwrite a rendered scene (allowed when its run outputs are absent or its config is the same).

    Raises
    ------
    FileExistsError
        The render would replace another scene as above.
    """
    meta = out / "scene.json"
    if not meta.exists():
        return
    if not force:
        raise FileExistsError(f"{out} already holds a rendered scene ({meta}); pass --force to overwrite it")
    import json  # noqa: PLC0415

    try:
        old = json.loads(meta.read_text()).get("config")
    except (ValueError, UnicodeDecodeError, AttributeError):
        old = None
    stale = [n for n in RUN_OUTPUTS if (out / n).exists()]
    if stale and old != config:
        raise FileExistsError(f"{out}: render --force of a different scene over the old scene's run outputs "
                              f"({', '.join(stale)}) would leave them beside the new run.yaml; remove them or "
                              "render into a new directory")
