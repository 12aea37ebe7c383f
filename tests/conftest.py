"""Shared fixtures: one real tiny LAMMPS run per test session (about 30 s on one core)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from inputs.cli import _run  # noqa: F401  (import check: the scene CLI must import)
from inputs.engine import run_stage
from inputs.render import STAGES, write_run_dir
from inputs.scene import Scene, load_config


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """A rendered and fully run tiny preset: prepare, shear, produce."""
    out = tmp_path_factory.mktemp("tiny")
    scene = Scene(load_config("tiny"))
    write_run_dir(scene, out)
    for stage in STAGES:
        result = run_stage(out, stage, expect_steps=scene.stage_end_step(stage), expect_atoms=scene.n_atoms, echo=False)
        (out / f"timing.{stage}.json").write_text(json.dumps({"wall_s": result.wall_s, "steps": result.steps}))
    return out
