"""Render a validated scene into LAMMPS decks (prepare, shear, produce) and the run's metadata (run.yaml).

Only numbers and names from fixed sets reach a deck: every template value goes through
deckvalues.checked (finite int/float, or a string from its whitelist) before jinja2 sees it.
"""
from __future__ import annotations

import math

import jinja2

from .deckvalues import checked
from .guards import halt_every
from .rundir import DATA_FILE, STAGES, TRAJECTORY
from .scene import FLOW_TYPES, RING_TYPE, WHEEL_TYPE, Scene

KE_SPEED_FACTOR = 5.0  # the stability guard: rms grain speed above 5 wheel speeds means a blow-up
TILED_FROM_RANKS = 4  # run.layout = auto: comm_style tiled + rcb from this many ranks (a grid below)
BALANCE_EVERY = 1000  # steps between fix balance's checks (tiled layout)


def layout(config: dict, ranks: int | None = None) -> str:
    """The processor layout the decks use: run.layout, or for auto (the default) tiled from TILED_FROM_RANKS ranks.

    Parameters
    ----------
    config : dict
        A scene config (run.layout, run.ranks).
    ranks : int, optional
        MPI ranks, replacing run.ranks.

    Returns
    -------
    str
        grid or tiled.
    """
    chosen = config["run"].get("layout", "auto")
    n = config["run"]["ranks"] if ranks is None else ranks
    if chosen == "auto":
        return "tiled" if n >= TILED_FROM_RANKS else "grid"
    return chosen


def _short(x: float) -> float:
    """x to 6 significant digits, so that the static base law's formulas read plainly in the deck."""
    return float(f"{x:.6g}")


def deck_values(scene: Scene) -> dict:
    """Every value a deck template uses, in sim units (length d, lj time).

    Parameters
    ----------
    scene : Scene
        The validated scene; liggghts.deck_values starts from the same values.

    Returns
    -------
    dict
        By template name: counts and steps; radii, diameters, skins and box_half in d; annulus_area in d^2;
        dt and wheel_period in sim time; wheel_speed and base_v_reg in d per sim time; kn, kt (force per d;
        hertz: force per d^1.5), gamma_n (1/sim time), damp_prepare (fix viscous, mass per sim time),
        ke_limit (mean kinetic energy per flowing grain, sim units);
        size_spread (grains.size_spread), spread_norm (1/sqrt(1 + s^2/3)) and spread_phase (the id sequence's
        offset from the seed, in [0, 1));
        the static base law's base_stick (d) and base_stick2 (its square), base_cap (mu_b g, d per sim time^2)
        and base_cap2, base_w2 (its spring's w^2, per sim time^2) and base_damp (2 w, critical damping, per
        sim time); frame_dt_s in paper s; names (contact_model,
        pair_style, base_law, layout, resume_from "none", contact_forces
        "normal_tangential": the contact dump's forces, see render_resume_deck); a fresh shear's resume_step 0,
        chunks_left (shear_max_chunks), torque_previous, pressure_previous, torque_before, pressure_before (0.0)
        and test_at_resume (0): see render_shear_resume_deck.
    """
    c = scene.config
    grow_from = c["protocol"]["grow_from"]
    mu_g, stick = c["contact"]["base_friction"] * c["contact"]["gravity"], c["contact"].get("base_stick_length", 1e-4)
    values = {
        "n_wheel": scene.n_wheel, "n_ring": scene.n_ring, "n_flow": scene.n_flow, "n_small": scene.n_small,
        "wheel_tooth_radius": scene.wheel_tooth_radius, "ring_tooth_radius": scene.ring_tooth_radius,
        "box_half": (scene.ring_backing_radius if scene.has_backing else scene.ring_tooth_radius)
                    + c["walls"]["tooth_diameter"] + 1.0,
        "n_wheel_backing": scene.n_wheel_backing, "n_ring_backing": scene.n_ring_backing,
        "wheel_backing_radius": scene.wheel_backing_radius, "ring_backing_radius": scene.ring_backing_radius,
        "trace_steps": scene.trace_steps,
        "insert_inner": c["geometry"]["wheel_radius"] + 0.5 * grow_from * scene.d_largest,
        "insert_outer": c["geometry"]["ring_radius"] - 0.5 * grow_from * scene.d_largest,
        "insert_overlap": grow_from * scene.d_largest,
        "large_fraction": scene.n_large / scene.n_flow,
        "d_small_start": grow_from * scene.d_small, "d_large_start": grow_from * scene.d_large,
        "size_spread": scene.size_spread, "spread_norm": _short(1.0 / math.sqrt(1.0 + scene.size_spread ** 2 / 3.0)),
        "spread_phase": _short((c["protocol"]["seed"] * 0.7548776662466927) % 1.0),
        "grow_factor": 1.0 / grow_from,
        "tooth_diameter": c["walls"]["tooth_diameter"], "density": c["grains"]["density"],
        "seed": c["protocol"]["seed"],
        "contact_model": c["contact"]["model"],
        "kn": c["contact"]["kn"], "kt": c["contact"]["kn"] * c["contact"]["kt_over_kn"],
        "restitution": c["contact"]["restitution"], "friction": c["contact"]["friction"],
        "skin": 0.3 * scene.d_large,
        "grow_skin": (1.0 - grow_from) * scene.d_largest + 0.3 * scene.d_large,
        "wheel_type": WHEEL_TYPE, "ring_type": RING_TYPE,
        "dt": scene.dt,
        "damp_prepare": 1.0 / (200.0 * scene.contact_time) * c["grains"]["density"],
        "grow_steps": c["protocol"]["grow_steps"], "relax_steps": c["protocol"]["relax_steps"],
        "thermo_every": c["output"]["thermo_every"],
        "wheel_speed": c["drive"]["wheel_speed"], "wheel_period": scene.wheel_period,
        "shear_min_steps": scene.shear_min_steps, "chunk_steps": scene.steady_chunk_steps,
        "max_chunks": scene.shear_max_chunks, "steady_tolerance": c["protocol"]["steady_tolerance"],
        "pair_style": c["contact"]["pair_style"], "gamma_n": scene.normal_damping_classic,
        "base_friction": c["contact"]["base_friction"], "rolling_friction": c["contact"]["rolling_friction"], "gravity": c["contact"]["gravity"],
        "base_v_reg": c["contact"]["base_v_reg_over_wheel"] * c["drive"]["wheel_speed"],
        "base_every": c["contact"].get("base_every", 1),
        "base_law": c["contact"].get("base_law", "regularised"), "base_stick": stick,
        "base_cap": mu_g, "base_cap2": _short(mu_g ** 2),
        "base_stick2": _short(stick ** 2), "base_w2": _short(mu_g / stick), "base_damp": _short(2.0 * math.sqrt(mu_g / stick)),
        "contact_every": scene.contact_every, "restart_every": scene.restart_every,
        "frame_every": scene.frame_every, "frame_dt_s": scene.frame_dt,
        "production_steps": scene.production_steps,
        "annulus_area": scene.annulus_area,
        "resume_from": "none", "contact_forces": "normal_tangential",
        "resume_step": 0, "chunks_left": scene.shear_max_chunks, "torque_previous": 0.0, "pressure_previous": 0.0,
        "torque_before": 0.0, "pressure_before": 0.0, "test_at_resume": 0,
        "layout": layout(c), "balance_every": BALANCE_EVERY,
        "ke_speed_factor": KE_SPEED_FACTOR, "halt_every": halt_every(c),
        "ke_limit": 0.5 * c["grains"]["density"] * math.pi / 4 * (KE_SPEED_FACTOR * c["drive"]["wheel_speed"]) ** 2
                    * (scene.d_small ** 2 * scene.n_small + scene.d_large ** 2 * scene.n_large) / scene.n_flow,
    }
    return values


def _env() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("inputs", "templates"),
        undefined=jinja2.StrictUndefined, keep_trailing_newline=True, autoescape=False)


def render_resume_deck(scene: Scene, restart: str, contact_forces: str = "normal_tangential") -> str:
    """The production deck continuing from one of its own restart files.

    Parameters
    ----------
    scene : Scene
        The scene of the stopped production, validated.
    restart : str
        The restart file to read, a name from rundir.RESUME_FILES.
    contact_forces : str
        What the stopped production's contact dump holds, so that the resumed blocks have its columns: "normal"
        (fx fy only: decks rendered before the tangential forces were dumped) or "normal_tangential" (fx fy p1 p2).

    Returns
    -------
    str
        The deck text (written as in.resume.lmp).
    """
    values = checked({**deck_values(scene), "resume_from": restart, "contact_forces": contact_forces})
    values["name"] = scene.config["name"]
    return _env().get_template("produce.in").render(**values)


def render_shear_more_deck(scene: Scene, torque_previous: float, pressure_previous: float) -> str:
    """The deck that shears one chunk more from steady.shear.restart and repeats the chunk test against the last one.

    Parameters
    ----------
    scene : Scene
        The scene of the shear stage, validated.
    torque_previous, pressure_previous : float
        The last chunk's mean wheel torque (force d) and 2D pressure (force per d), sim units, from
        torque_shear.dat.

    Returns
    -------
    str
        The deck text (written as in.shear_more.lmp; it writes torque_shear.more.dat, shear_trace.more.dat and
        steady.more.restart).
    """
    values = checked({**deck_values(scene), "torque_previous": float(torque_previous),
                      "pressure_previous": float(pressure_previous)})
    values["name"] = scene.config["name"]
    return _env().get_template("shear_more.in").render(**values)


def render_shear_resume_deck(scene: Scene, restart: str, step: int, torque_previous: float = 0.0,
                             pressure_previous: float = 0.0, before: tuple[float, float] | None = None) -> str:
    """The shear deck continuing a stopped shear from one of its chunk restarts, on the same clock.

    From a step before the minimum it shears up to shear_min_steps and then runs the chunk test as the shear
    deck does; from a step at or past it, the chunk that ended there is the first one compared, and from one
    past the minimum's first chunk (`before` given) the deck first makes the test the stopped deck was due to
    make at `step` (it may have stopped between its restart and its verdict). Only the chunks left under
    shear_max_steps run.

    Parameters
    ----------
    scene : Scene
        The validated scene whose shear stopped.
    restart : str
        Which chunk restart the deck starts from: shear.a.restart or shear.b.restart (rundir.SHEAR_RESTARTS).
    step : int
        That restart's timestep, a whole number of chunks.
    torque_previous, pressure_previous : float
        The mean wheel torque (force d) and 2D pressure (force per d), sim units, of the chunk that ended at
        `step` (torque_shear.dat); used when `step` >= shear_min_steps.
    before : tuple of float, optional
        The same two means of the chunk before it, for the test at `step` (when `step` > shear_min_steps).

    Returns
    -------
    str
        The deck text (written as in.shear_resume.lmp; it writes torque_shear.resume.dat, shear_trace.resume.dat,
        the shear restarts and steady.restart).
    """
    done = max(0, step - scene.shear_min_steps) // scene.steady_chunk_steps
    values = checked({**deck_values(scene), "resume_from": restart, "resume_step": int(step),
                      "chunks_left": max(0, scene.shear_max_chunks - done),
                      "torque_previous": float(torque_previous), "pressure_previous": float(pressure_previous),
                      "torque_before": float(before[0]) if before else 0.0,
                      "pressure_before": float(before[1]) if before else 0.0, "test_at_resume": int(before is not None)})
    values["name"] = scene.config["name"]
    return _env().get_template("shear.in").render(**values)


def render_decks(scene: Scene) -> dict[str, str]:
    """LAMMPS deck text per stage.

    Parameters
    ----------
    scene : Scene
        A validated scene whose run.engine is lammps.

    Returns
    -------
    dict of str to str
        Deck text per stage (prepare, shear, produce).
    """
    values = checked(deck_values(scene))
    values["name"] = scene.config["name"]  # validated by the schema: ^[A-Za-z0-9_-]{1,40}$, used only in a comment
    env = _env()
    return {stage: env.get_template(f"{stage}.in").render(**values) for stage in STAGES}


def run_metadata(scene: Scene) -> dict:
    """run.yaml: what an analysis needs to read this run's trajectory (geometry in sim units = d).

    Parameters
    ----------
    scene : Scene
        The validated scene (also the base of liggghts.run_metadata).

    Returns
    -------
    dict
        trajectory and topology file names, center, wheel_radius and ring_radius (d), diameter (1.0: trajectory
        length units per d), frame_dt (paper s), sense, flow_types, wall_types, wheel_speed_d_per_s (the paper's V_0,
        d/s), paper_seconds_per_sim_time, dt_sim (sim time), frame_every (steps), n_flow, n_atoms, scene name.
    """
    return {
        "trajectory": TRAJECTORY["lammps"],
        "topology": DATA_FILE,
        "center": [0.0, 0.0],
        "wheel_radius": float(scene.config["geometry"]["wheel_radius"]),
        "ring_radius": float(scene.config["geometry"]["ring_radius"]),
        "diameter": 1.0,
        "frame_dt": float(scene.frame_dt),
        "sense": 1,
        "flow_types": list(FLOW_TYPES),
        "wall_types": [WHEEL_TYPE, RING_TYPE],
        "wheel_speed_d_per_s": float(scene.paper_v0),
        "paper_seconds_per_sim_time": float(scene.paper_seconds_per_sim_time),
        "dt_sim": float(scene.dt),
        "frame_every": int(scene.frame_every),
        "n_flow": int(scene.n_flow),
        "n_atoms": int(scene.n_atoms),
        "scene": scene.config["name"],
    }
