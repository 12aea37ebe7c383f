"""Shared fixtures: one real tiny LAMMPS run per test session (about 30 s on one core)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from inputs.cli import run_checked_stage
from inputs.render import STAGES, write_run_dir
from inputs.scene import Scene, load_config


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Path:
    """A rendered and fully run tiny preset: prepare, shear, produce."""
    out = tmp_path_factory.mktemp("tiny")
    scene = Scene(load_config("tiny"))
    write_run_dir(scene, out)
    for stage in STAGES:
        record = run_checked_stage(scene, out, stage, echo=False)
        record.pop("result")
        (out / f"timing.{stage}.json").write_text(json.dumps(record))
    return out
