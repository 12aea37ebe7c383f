"""grains.size_spread: each flowing grain's diameter spread about its species' (area fraction kept), in real LAMMPS."""
import subprocess
import sys

import numpy as np
import pytest

from inputs.liggghts import LiggghtsError
from inputs.packing import read_sphere_atoms
from inputs.render import deck_values, render_decks
from inputs.scene import Scene, SceneError, load_config


def test_the_spread_is_validated_named_and_refused_for_liggghts():
    with pytest.raises(SceneError, match=r"grains\.size_spread.*0\.15"):
        load_config("tiny", overrides={"grains": {"size_spread": 0.2}})
    with pytest.raises(LiggghtsError, match=r"grains\.size_spread = 0\.1: run\.engine = liggghts"):
        load_config("tiny", overrides={"grains": {"size_spread": 0.1}, "run": {"engine": "liggghts", "ranks": 1}})


def test_no_spread_renders_the_two_sizes_and_a_spread_shortens_the_step_to_the_smallest_grain():
    plain, spread = Scene(load_config("tiny")), Scene(load_config("tiny", overrides={"grains": {"size_spread": 0.1}}))
    assert "size_spread" not in plain.config["grains"] and "v_dflow" not in render_decks(plain)["prepare"]
    assert "set             type 1*2 diameter v_dflow" in render_decks(spread)["prepare"]
    assert spread.d_smallest == pytest.approx(plain.d_small * 0.9 / np.sqrt(1 + 0.01 / 3))
    assert spread.dt / plain.dt == pytest.approx(spread.d_smallest / plain.d_small)  # t_c ~ sqrt(m) ~ d
    assert spread.n_flow == plain.n_flow  # the spread keeps each species' mean area
    grow = 1 - spread.config["protocol"]["grow_from"]  # the skin covers the largest grain's growth, with margin
    assert deck_values(spread)["grow_skin"] - grow * spread.d_largest == pytest.approx(0.3 * spread.d_large)


@pytest.mark.lammps
def test_a_spread_run_prepares_at_the_target_area_fraction_and_dumps_touching_pairs_only(tmp_path):
    """Prepared diameters spread uniformly about each species' at the target area fraction; the production's
    contact dump (ids and forces over the same pairs) holds touching pairs only."""
    from postproc.contacts import read_contacts

    run = tmp_path / "spread"
    for args in (["render", "--preset", "tiny", "--set", "grains.size_spread=0.1", "--set", "protocol.require_steady=false",
                  "--set", "protocol.production_s=20.0", "--set", "output.contact_dt_s=5.0", "--out", str(run)],
                 ["run", str(run), "--quiet"]):
        out = subprocess.run([sys.executable, "-m", "postproc.cli", *args], cwd=tmp_path, capture_output=True, text=True)
        assert out.returncode == 0, out.stdout + out.stderr
    scene = Scene(load_config("tiny", overrides={"grains": {"size_spread": 0.1}}))
    atoms = read_sphere_atoms(run / "system.data")
    norm = 1 / np.sqrt(1 + 0.1 ** 2 / 3)
    for t, d0, n in ((1, scene.d_small, scene.n_small), (2, scene.d_large, scene.n_large)):
        d = atoms["diameter"][atoms["type"] == t]
        assert len(d) == n
        u = (d / (d0 * norm) - 1) / 0.1  # back to u, uniform on [-1, 1)
        assert u.min() >= -1 - 1e-6 and u.max() < 1 + 1e-6
        assert u.min() < -1 + 8 / n and u.max() > 1 - 8 / n  # over the whole range (n grains: P(miss) ~ e^-4)
        assert abs(u.mean()) < 3 / np.sqrt(3 * n) and np.std(u) == pytest.approx(1 / np.sqrt(3), rel=0.15)
    flow = np.isin(atoms["type"], (1, 2))
    area = np.pi / 4 * np.sum(atoms["diameter"][flow] ** 2) / scene.annulus_area
    assert area == pytest.approx(scene.area_fraction, rel=0.01)  # the spread keeps the area fraction
    pairs = read_contacts(str(run / "contacts.dump")).entries
    radius = dict(zip(atoms["id"], atoms["diameter"] / 2))
    reach = pairs["id_i"].map(radius).to_numpy() + pairs["id_j"].map(radius).to_numpy()
    assert len(pairs) > 50 and (pairs["dist"].to_numpy() < reach + 1e-9).all()  # every dumped pair touches
