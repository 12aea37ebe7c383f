"""The same scene on LIGGGHTS (Debian's LIGGGHTS-PUBLIC 3.8.0, /usr/bin/liggghts): decks, run metadata, units.

LIGGGHTS's granular models want SI or cgs units, so the scene (lengths in mean diameters d, 2D
density per d^2, lj time) is mapped onto cgs with three unit choices; every dimensionless number
(kn dt^2 / m, restitution, friction, kt/kn, dt/t_c, wheel speed in d per contact time, area
fraction, counts, steps) is unchanged, so a LIGGGHTS run is the LAMMPS run's physics in other units:

  length  L0 = 0.46 cm                 the paper's mean diameter d = (0.42 + 0.50)/2 cm
  mass    M0 = 1 g                     one sim mass unit (a disc of area d^2 at grains.density = 1)
  time    T0 = paper_seconds_per_sim_time s   so that one LIGGGHTS second IS one paper second:
          T0 = V_sim / V_0 with V_0 = 2 pi f 44.6 d the paper's wheel speed (0.535 s at the presets')

  derived: force F0 = M0 L0 / T0^2 (dyn), stiffness kn: M0 / T0^2 (dyn/cm), 2D density: M0 / L0^2
  (g/cm^2, LIGGGHTS's `set density` in 2D is mass per area: m = pi r^2 rho), damping rates 1/T0,
  2D pressure (force per length) M0 / T0^2, torque M0 L0^2 / T0^2.

Steps are the same integers on both engines (dt_engine = dt_sim T0), so frame_every, chunk sizes
and production_steps are identical and run.yaml's `frame_dt` (paper s) is the same number.
Trajectory coordinates are in cm: run.yaml gives wheel_radius in cm and `diameter: 0.46` (cm per d),
so the analysis returns lengths in d, as for the LAMMPS run. Thermo torque and pressure are
printed in sim units (divided by their unit in the deck), so the steady-state verdict and the
inertial-number check of `couette run` read the same numbers as for LAMMPS.

Contact law. LAMMPS's `pair_style granular hooke kn e ... damping coeff_restitution` is a linear
spring kn with the normal damping eta_n = 2 zeta sqrt(m_eff kn), zeta = -ln e / sqrt(pi^2 + ln^2 e),
for every pair (exact restitution e), plus `tangential linear_history kt 0 mu` (no tangential
damping, Coulomb limit mu |F_n|). LIGGGHTS's `model hooke` derives kn from Young's modulus, a
characteristic velocity and each pair's radius and mass, and fixes kt = kn, so it cannot be given
the same constant kn and kt/kn; its `model hooke/stiffness` takes kn, kt and gamman per type pair
(`fix property/global ... peratomtypepair`) with eta_n = m_eff gamman. The masses of the four
types are fixed (small, large, wheel teeth, ring teeth; rho pi d^2 / 4), so gamman_ij =
2 zeta sqrt(kn / m_eff,ij) reproduces LAMMPS's restitution for every pair exactly; `pair_style
classic` (gran/hooke/history: one gamma_n for every pair) maps to gamman_ij = gamma_n.
`tangential history` with `tangential_damping off` is LAMMPS's linear_history with xgamma_t = 0.

What LIGGGHTS 3.8 cannot do here (LiggghtsError before any run):
  * contact.model = hertz: LIGGGHTS's hertz ties kt/kn to Poisson's ratio (kt/kn = 3(1-nu)/(2-nu),
    1 to 1.5 for 0 <= nu <= 0.5) and hertz/stiffness damps with sqrt(R delta) instead of LAMMPS's
    (R delta)^(1/4); neither is LAMMPS's hertz + mindlin + coeff_restitution.
  * run.ranks > 1 through the project's mpirun: the mpich wheel's mpirun cannot start Debian's
    OpenMPI-linked liggghts (checked by `check_supported` with the ranks the run asks for).
Differences that stay (documented, not errors): LIGGGHTS rotates the tangential history onto the
contact plane by projection (LAMMPS keeps its magnitude); growth uses absolute diameters per type
(LIGGGHTS's `fix adapt ... scale yes` compounds each step) and resets the disc masses after growth
(its fix adapt rescales masses as spheres); the initial packing comes from this module's seeded
random sequential insertion, since LIGGGHTS's create_atoms has no `overlap` keyword.
"""
from __future__ import annotations

import math

import jinja2
import numpy as np

from . import render
from .deckvalues import checked
from .rundir import STAGES, TRAJECTORY
from .scene import FLOW_TYPES, RING_TYPE, WHEEL_TYPE, LiggghtsError, Scene, check_engine

LENGTH_UNIT_CM = 0.46  # d, the paper's mean diameter (section II: d_S = 0.42 cm, d_L = 0.50 cm)
MASS_UNIT_G = 1.0
N_TYPES = 4


def units(scene: Scene) -> dict:
    """The cgs value of one sim unit of each quantity (length d, mass, time, and derived).

    Parameters
    ----------
    scene : Scene
        The scene (its paper_seconds_per_sim_time is the time unit).

    Returns
    -------
    dict of str to float
        length_cm (cm per d), mass_g (g), time_s (paper s per sim time), velocity (cm/s), acceleration
        (cm/s^2), force (dyn), stiffness (dyn/cm), rate (1/s), areal_density (g/cm^2), damping (g/s),
        pressure_2d (dyn/cm), torque (dyn cm), area (cm^2).
    """
    L0, M0 = LENGTH_UNIT_CM, MASS_UNIT_G
    T0 = scene.paper_seconds_per_sim_time
    return {
        "length_cm": L0, "mass_g": M0, "time_s": T0,
        "velocity": L0 / T0, "acceleration": L0 / T0 ** 2, "force": M0 * L0 / T0 ** 2,
        "stiffness": M0 / T0 ** 2, "rate": 1.0 / T0, "areal_density": M0 / L0 ** 2,
        "damping": M0 / T0, "pressure_2d": M0 / T0 ** 2, "torque": M0 * L0 ** 2 / T0 ** 2,
        "area": L0 ** 2,
    }


def check_supported(scene: Scene, ranks: int | None = None) -> None:
    """Raise LiggghtsError, naming the field, for what LIGGGHTS 3.8 cannot run as LAMMPS would.

    scene.check_engine as for a liggghts scene, whatever the scene's run.engine.

    Parameters
    ----------
    scene : Scene
        The scene.
    ranks : int, optional
        MPI ranks, replacing run.ranks.

    Raises
    ------
    LiggghtsError
        contact.model is not hooke, or more than one rank.
    """
    check_engine({**scene.config, "run": {**scene.config["run"], "engine": "liggghts"}}, ranks)


def _type_masses(scene: Scene) -> list[float]:
    """Mass of each type 1..4 in sim units (2D discs: rho pi d^2 / 4)."""
    rho = scene.config["grains"]["density"]
    tooth = scene.config["walls"]["tooth_diameter"]
    return [rho * math.pi / 4 * dd ** 2 for dd in (scene.d_small, scene.d_large, tooth, tooth)]


def pair_matrices(scene: Scene) -> dict[str, list[list[float]]]:
    """Per-type-pair contact coefficients in sim units, for LIGGGHTS's hooke/stiffness.

    Parameters
    ----------
    scene : Scene
        The validated scene (run.engine = liggghts).

    Returns
    -------
    dict of str to list of list of float
        4 x 4 matrices (types small, large, wheel teeth, ring teeth): kn and kt (force per d), gamman and
        gammat (1/sim time; eta_n = m_eff gamman; gammat is 0), friction (dimensionless).
    """
    c = scene.config["contact"]
    kn, kt = c["kn"], c["kn"] * c["kt_over_kn"]
    ln_e = math.log(c["restitution"])
    zeta = -ln_e / math.sqrt(math.pi ** 2 + ln_e ** 2)
    m = _type_masses(scene)
    gamman = []
    for i in range(N_TYPES):
        row = []
        for j in range(N_TYPES):
            if c["pair_style"] == "classic":
                row.append(scene.normal_damping_classic)
            else:
                m_eff = m[i] * m[j] / (m[i] + m[j])
                row.append(2 * zeta * math.sqrt(kn / m_eff))
        gamman.append(row)
    full = lambda v: [[v] * N_TYPES for _ in range(N_TYPES)]
    return {"kn": full(kn), "kt": full(kt), "gamman": gamman, "gammat": full(0.0), "friction": full(c["friction"])}


def insertion(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Initial positions and types of every atom, placed in this module rather than by the engine.

    Wheel teeth, ring teeth, wheel and ring backing rows, then the flowing grains placed by seeded random
    sequential insertion in the annulus (centre distance >= grow_from d_L, as LAMMPS's create_atoms ...
    overlap); n_large of them, chosen at random, are type 2, the rest type 1.

    Parameters
    ----------
    scene : Scene
        The validated scene; its geometry, counts and protocol.seed fix the placement.

    Returns
    -------
    xy : numpy.ndarray
        (n_atoms, 2) positions, in d.
    types : numpy.ndarray
        (n_atoms,) atom types (int).

    Raises
    ------
    LiggghtsError
        The grains do not fit at protocol.grow_from within 1000 tries per grain.
    """
    v = render.deck_values(scene)
    xy, types = [], []
    for n, radius, t in ((scene.n_wheel, scene.wheel_tooth_radius, WHEEL_TYPE),
                         (scene.n_ring, scene.ring_tooth_radius, RING_TYPE),
                         (scene.n_wheel_backing, scene.wheel_backing_radius, WHEEL_TYPE),
                         (scene.n_ring_backing, scene.ring_backing_radius, RING_TYPE)):
        a = 2 * math.pi * np.arange(n) / n
        xy.append(np.column_stack([radius * np.cos(a), radius * np.sin(a)]))
        types.append(np.full(n, t))
    rng = np.random.default_rng(scene.config["protocol"]["seed"])
    r_in, r_out, gap = v["insert_inner"], v["insert_outer"], v["insert_overlap"]
    cell = gap
    grid: dict[tuple[int, int], list[int]] = {}
    pts = np.empty((scene.n_flow, 2))
    n_placed, max_try = 0, 1000 * scene.n_flow
    tries = 0
    while n_placed < scene.n_flow:
        tries += 1
        if tries > max_try:
            raise LiggghtsError(
                f"grains.area_fraction = {scene.config['grains']['area_fraction']}: could place only {n_placed} of "
                f"{scene.n_flow} grains at protocol.grow_from = {scene.config['protocol']['grow_from']} "
                f"in {max_try} tries; lower protocol.grow_from")
        r = math.sqrt(rng.uniform(r_in ** 2, r_out ** 2))
        a = rng.uniform(0.0, 2 * math.pi)
        p = (r * math.cos(a), r * math.sin(a))
        ci, cj = int(math.floor(p[0] / cell)), int(math.floor(p[1] / cell))
        ok = True
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                for k in grid.get((ci + di, cj + dj), ()):
                    if (pts[k, 0] - p[0]) ** 2 + (pts[k, 1] - p[1]) ** 2 < gap * gap:
                        ok = False
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            pts[n_placed] = p
            grid.setdefault((ci, cj), []).append(n_placed)
            n_placed += 1
    flow_types = np.full(scene.n_flow, FLOW_TYPES[0])
    flow_types[rng.choice(scene.n_flow, size=scene.n_large, replace=False)] = FLOW_TYPES[1]
    xy.append(pts)
    types.append(flow_types)
    return np.concatenate(xy), np.concatenate(types).astype(int)


def deck_values(scene: Scene) -> dict:
    """Every value a LIGGGHTS template uses, in cgs (see the module docstring); steps are plain integers.

    Parameters
    ----------
    scene : Scene
        A validated liggghts scene (render.deck_values gives its sim-unit values).

    Returns
    -------
    dict
        Lengths in cm, dt and wheel_period in paper s, wheel_speed in cm/s (wheel_speed_sim in d per sim time),
        density in g/cm^2, damping in g/s, gravity in cm/s^2, annulus_area in cm^2, pressure_unit (dyn/cm)
        and torque_unit (dyn cm) per sim unit, frame_dt_s in paper s, m_<name> the pair_matrices in cgs
        (flattened tuples); counts and steps unchanged.

    Raises
    ------
    LiggghtsError
        What LIGGGHTS cannot run (check_supported).
    """
    check_supported(scene)
    u = units(scene)
    v = render.deck_values(scene)
    c = scene.config
    L, T = u["length_cm"], u["time_s"]
    out = {
        "n_wheel": v["n_wheel"], "n_ring": v["n_ring"], "n_flow": v["n_flow"], "n_small": v["n_small"],
        "n_atoms": scene.n_atoms,
        "box_half": v["box_half"] * L, "box_z": 0.5 * L,
        "d_small_start": v["d_small_start"] * L, "d_large_start": v["d_large_start"] * L,
        "d_small": scene.d_small * L, "d_large": scene.d_large * L,
        "tooth_diameter": v["tooth_diameter"] * L,
        "density": c["grains"]["density"] * u["areal_density"],
        "skin": v["skin"] * L, "grow_skin": v["grow_skin"] * L,
        "wheel_type": WHEEL_TYPE, "ring_type": RING_TYPE, "n_types": N_TYPES,
        "dt": scene.dt * T,
        "damp_prepare": v["damp_prepare"] * u["damping"],
        "grow_steps": v["grow_steps"], "relax_steps": v["relax_steps"], "thermo_every": v["thermo_every"],
        "wheel_speed": v["wheel_speed"] * u["velocity"], "wheel_speed_sim": v["wheel_speed"],
        "wheel_period": scene.wheel_period * T,
        "shear_min_steps": v["shear_min_steps"], "chunk_steps": v["chunk_steps"], "trace_steps": v["trace_steps"],
        "max_chunks": v["max_chunks"], "steady_tolerance": v["steady_tolerance"],
        "base_friction": v["base_friction"], "gravity": v["gravity"] * u["acceleration"],
        "base_v_reg": v["base_v_reg"] * u["velocity"],
        "contact_every": v["contact_every"], "restart_every": v["restart_every"],
        "frame_every": v["frame_every"], "frame_dt_s": v["frame_dt_s"],
        "production_steps": v["production_steps"],
        "annulus_area": v["annulus_area"] * u["area"],
        "pressure_unit": u["pressure_2d"], "torque_unit": u["torque"],
        "pair_model": "hooke/stiffness",
    }
    scale = {"kn": u["stiffness"], "kt": u["stiffness"], "gamman": u["rate"], "gammat": u["rate"], "friction": 1.0}
    for name, matrix in pair_matrices(scene).items():
        out[f"m_{name}"] = tuple(x * scale[name] for row in matrix for x in row)
    return out


def _checked(values: dict) -> dict:
    """Numbers (finite), names from the whitelist, or tuples of finite numbers (rendered space-separated)."""
    return checked(values)


def _atom_lines(scene: Scene) -> str:
    xy, types = insertion(scene)
    xy = xy * LENGTH_UNIT_CM
    if not np.isfinite(xy).all():
        raise ValueError("insertion produced non-finite positions")
    return "\n".join(f"create_atoms    {int(t)} single {float(x)!r} {float(y)!r} 0.0 units box"
                     for (x, y), t in zip(xy, types))


def _env() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("inputs", "templates/liggghts"),
        undefined=jinja2.StrictUndefined, keep_trailing_newline=True, autoescape=False)


def render_decks(scene: Scene) -> dict[str, str]:
    """LIGGGHTS deck text per stage, written as in.<stage>.lmp like LAMMPS's.

    Parameters
    ----------
    scene : Scene
        The validated scene to write LIGGGHTS decks for.

    Returns
    -------
    dict of str to str
        Deck text per stage (prepare, shear, produce).
    """
    values = _checked(deck_values(scene))
    values["name"] = scene.config["name"]  # schema: ^[A-Za-z0-9_-]{1,40}$, used only in a comment
    values["atoms"] = _atom_lines(scene)  # built from checked finite floats and integer types only
    env = _env()
    return {stage: env.get_template(f"{stage}.in").render(**values) for stage in STAGES}


def run_metadata(scene: Scene) -> dict:
    """run.yaml for a LIGGGHTS run: the text dump in cm, geometry in cm, diameter = cm per d.

    Starts from render.run_metadata and rescales it to the engine's cgs units.

    Parameters
    ----------
    scene : Scene
        The validated scene, run.engine = liggghts.

    Returns
    -------
    dict
        render.run_metadata's keys with wheel_radius and ring_radius in cm, diameter (cm per d), the engine's
        units (engine_time_unit_s, engine_dt_s in paper s) and, with contact dumps, their columns and units
        (length cm, force dyn).
    """
    meta = render.run_metadata(scene)
    u = units(scene)
    L = u["length_cm"]
    meta.update({
        "engine": "liggghts",
        "trajectory": TRAJECTORY["liggghts"],
        # the dump carries id and type itself; system.data (prepared packing, cm; LIGGGHTS writes its density
        # column as the 3D-equivalent m / (4/3 pi r^3)) is kept for readers that expect a topology key
        "topology": "system.data",
        "wheel_radius": float(scene.config["geometry"]["wheel_radius"]) * L,
        "ring_radius": float(scene.config["geometry"]["ring_radius"]) * L,
        "diameter": L,
        "length_unit": "cm",
        "engine_units": "cgs",
        "engine_time_unit_s": float(u["time_s"]),
        "engine_dt_s": float(scene.dt * u["time_s"]),
        "paper_seconds_per_engine_second": 1.0,
    })
    if scene.contact_every > 0:
        meta["contacts"] = "contacts.dump"
        # not LAMMPS's layout (index id1 id2 dist dx dy fx fy, sim units): LIGGGHTS's pair/gran/local pos id force, cgs
        meta["contacts_columns"] = ["x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz"]
        meta["contacts_units"] = {"length": "cm", "force": "dyn", "force_per_sim_unit": float(u["force"])}
    return meta
