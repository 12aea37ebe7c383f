"""Derived numbers of a validated scene config: grain counts, walls, time step, the paper's clock, stage steps.

Lengths in mean diameters d (d = (d_S + d_L)/2 = 1 sim length unit), masses from a 2D density per d^2, sim time
in LAMMPS lj units; the paper's clock in seconds is reached through the wheel's surface speed:
t_paper = t_sim * V_sim / V_0, V_0 = 2 pi f R_i,paper. Validation and loading live in inputs.scene.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

PAPER_WHEEL_RADIUS_D = 44.6  # R_i = 20.5 cm / 0.46 cm (paper, section II)
FLOW_TYPES = (1, 2)  # small, large
WHEEL_TYPE, RING_TYPE = 3, 4


@dataclass(frozen=True)
class Scene:
    """Derived numbers of a validated config (sim units: length d, lj time; the paper's clock in seconds).

    Parameters
    ----------
    config : dict
        A validated scene config (inputs.scene.validate).
    """

    config: dict

    # --- grains ---
    @property
    def d_small(self) -> float:
        """Small-grain diameter d_S in d: 2 d_S / (d_S + d_L) of the configured diameters."""
        g = self.config["grains"]
        return 2.0 * g["small_diameter"] / (g["small_diameter"] + g["large_diameter"])

    @property
    def d_large(self) -> float:
        """Large-grain diameter d_L in d: 2 - d_small."""
        return 2.0 - self.d_small

    @property
    def size_spread(self) -> float:
        """grains.size_spread s (dimensionless, 0 when absent): diameters (1 + s u)/sqrt(1 + s^2/3) x the species'."""
        return float(self.config["grains"].get("size_spread", 0.0))

    @property
    def d_smallest(self) -> float:
        """The smallest flowing grain's diameter in d: d_small (1 - s)/sqrt(1 + s^2/3), s the size spread."""
        s = self.size_spread
        return self.d_small * (1.0 - s) / math.sqrt(1.0 + s * s / 3.0)

    @property
    def d_largest(self) -> float:
        """The largest flowing grain's diameter in d: d_large (1 + s)/sqrt(1 + s^2/3), s the size spread."""
        s = self.size_spread
        return self.d_large * (1.0 + s) / math.sqrt(1.0 + s * s / 3.0)

    @property
    def annulus_area(self) -> float:
        """Area between the wheel's and the ring's surfaces, pi (R_o^2 - R_i^2), in d^2."""
        g = self.config["geometry"]
        return math.pi * (g["ring_radius"] ** 2 - g["wheel_radius"] ** 2)

    @property
    def small_fraction(self) -> Fraction:
        """Number fraction of small grains, as a Fraction of denominator at most 100 (dimensionless)."""
        return Fraction(self.config["grains"]["small_fraction"]).limit_denominator(100)

    @property
    def n_flow(self) -> int:
        """Number of flowing grains giving the target area fraction, a multiple of the fraction's denominator."""
        f = self.small_fraction
        mean_area = math.pi / 4 * (float(f) * self.d_small ** 2 + (1 - float(f)) * self.d_large ** 2)
        n = self.config["grains"]["area_fraction"] * self.annulus_area / mean_area
        q = f.denominator
        return max(q, int(round(n / q)) * q)

    @property
    def n_large(self) -> int:
        """Number of large flowing grains (type 2)."""
        return self.n_flow - int(self.n_flow * self.small_fraction)

    @property
    def n_small(self) -> int:
        """Number of small flowing grains (type 1)."""
        return self.n_flow - self.n_large

    @property
    def area_fraction(self) -> float:
        """Area fraction actually built, dimensionless (differs from the target by the rounding of n_flow)."""
        return math.pi / 4 * (self.n_small * self.d_small ** 2 + self.n_large * self.d_large ** 2) / self.annulus_area

    # --- walls ---
    @property
    def wheel_tooth_radius(self) -> float:
        """Radius of the wheel teeth's centres, R_i - tooth_diameter / 2, in d."""
        return self.config["geometry"]["wheel_radius"] - 0.5 * self.config["walls"]["tooth_diameter"]

    @property
    def ring_tooth_radius(self) -> float:
        """Radius of the ring teeth's centres, R_o + tooth_diameter / 2, in d."""
        return self.config["geometry"]["ring_radius"] + 0.5 * self.config["walls"]["tooth_diameter"]

    def _n_teeth(self, radius: float) -> int:
        w = self.config["walls"]
        return int(math.floor(2 * math.pi * radius / (w["tooth_diameter"] + w["tooth_gap"])))

    @property
    def n_wheel(self) -> int:
        """Number of wheel teeth: whole (tooth diameter + gap) arcs on wheel_tooth_radius."""
        return self._n_teeth(self.wheel_tooth_radius)

    @property
    def n_ring(self) -> int:
        """Number of ring teeth: whole (tooth diameter + gap) arcs on ring_tooth_radius."""
        return self._n_teeth(self.ring_tooth_radius)

    @property
    def has_backing(self) -> bool:
        """Teeth with gaps get a backing row: touching glued grains one tooth diameter behind the teeth, so
        grains sit in the notches but cannot pass into the wheel or out through the ring."""
        return self.config["walls"]["tooth_gap"] > 0

    def _n_backing(self, radius: float) -> int:
        return int(math.floor(2 * math.pi * radius / self.config["walls"]["tooth_diameter"])) if self.has_backing else 0

    @property
    def wheel_backing_radius(self) -> float:
        """Radius of the wheel's backing row, one tooth diameter inside its teeth, in d."""
        return self.wheel_tooth_radius - self.config["walls"]["tooth_diameter"]

    @property
    def n_wheel_backing(self) -> int:
        """Number of grains in the wheel's backing row (0 without a backing)."""
        return self._n_backing(self.wheel_backing_radius)

    @property
    def ring_backing_radius(self) -> float:
        """Radius of the ring's backing row, one tooth diameter outside its teeth, in d."""
        return self.ring_tooth_radius + self.config["walls"]["tooth_diameter"]

    @property
    def n_ring_backing(self) -> int:
        """Number of grains in the ring's backing row (0 without a backing)."""
        return self._n_backing(self.ring_backing_radius)

    @property
    def n_atoms(self) -> int:
        """Number of atoms: flowing grains, wheel and ring teeth and their backing rows."""
        return self.n_flow + self.n_wheel + self.n_ring + self.n_wheel_backing + self.n_ring_backing

    # --- time ---
    @property
    def contact_time(self) -> float:
        """Binary contact time of two of the smallest grains (hooke, with restitution damping), sim time."""
        c, g = self.config["contact"], self.config["grains"]
        m = g["density"] * math.pi / 4 * self.d_smallest ** 2
        m_eff = m / 2
        ln_e = math.log(c["restitution"])
        zeta2 = ln_e ** 2 / (math.pi ** 2 + ln_e ** 2)
        omega0 = math.sqrt(self.contact_stiffness / m_eff)
        return math.pi / (omega0 * math.sqrt(1.0 - zeta2))

    @property
    def contact_stiffness(self) -> float:
        """Linear-equivalent normal stiffness (force per d): kn for hooke; for hertz, the tangent
        stiffness at a reference overlap of 1% of d between two small grains."""
        c = self.config["contact"]
        if c["model"] == "hooke":
            return c["kn"]
        r_eff = self.d_small / 4  # R_i R_j / (R_i + R_j) for two small grains
        return 1.5 * c["kn"] * math.sqrt(r_eff * 0.01)

    @property
    def dt(self) -> float:
        """Time step in sim time units: contact_time x time.dt_over_tc."""
        return self.contact_time * self.config["time"]["dt_over_tc"]

    @property
    def wheel_period(self) -> float:
        """Sim time for one wheel revolution (surface at R_i moves at wheel_speed)."""
        return 2 * math.pi * self.config["geometry"]["wheel_radius"] / self.config["drive"]["wheel_speed"]

    @property
    def paper_v0(self) -> float:
        """The paper's wheel surface speed V_0 in d/s at the configured frequency (0.28 d/s at 1 mHz)."""
        return 2 * math.pi * self.config["drive"]["paper_frequency_mhz"] * 1e-3 * PAPER_WHEEL_RADIUS_D

    @property
    def paper_seconds_per_sim_time(self) -> float:
        """Paper seconds per sim time unit: drive.wheel_speed (d per sim time) / paper_v0 (d/s)."""
        return self.config["drive"]["wheel_speed"] / self.paper_v0

    @property
    def frame_every(self) -> int:
        """Steps between frames, from output.frame_dt_s (paper seconds)."""
        return max(1, int(round(self.config["output"]["frame_dt_s"] / (self.dt * self.paper_seconds_per_sim_time))))

    @property
    def frame_dt(self) -> float:
        """The frame interval actually used, paper seconds (the integer step count is the source of truth)."""
        return self.frame_every * self.dt * self.paper_seconds_per_sim_time

    @property
    def production_frames(self) -> int:
        """Frame intervals in production: protocol.production_s / frame_dt, at least 2 (the
        trajectory holds production_frames + 1 frames: step 0 is written too)."""
        return max(2, int(round(self.config["protocol"]["production_s"] / self.frame_dt)))

    @property
    def production_steps(self) -> int:
        """Production length in steps: production_frames x frame_every."""
        return self.production_frames * self.frame_every

    @property
    def normal_damping_classic(self) -> float:
        """gamma_n (1/sim time) of gran/hooke/history giving the configured restitution for two small grains."""
        c, g = self.config["contact"], self.config["grains"]
        m_eff = g["density"] * math.pi / 4 * self.d_small ** 2 / 2
        ln_e = math.log(c["restitution"])
        zeta = -ln_e / math.sqrt(math.pi ** 2 + ln_e ** 2)
        return 2 * zeta * math.sqrt(c["kn"] / m_eff)

    def _steps(self, revolutions: float) -> int:
        return int(round(revolutions * self.wheel_period / self.dt))

    @property
    def steady_chunk_steps(self) -> int:
        """Steps per steady-state chunk (its mean torque is compared with the previous chunk's), rounded up to whole
        fifties so that k chunks span at least k chunk revolutions (and shear_min_steps adds no chunk beyond
        shear_revolutions) and five trace rows of whole tens fill a chunk exactly."""
        exact = self.config["protocol"]["steady_chunk_revolutions"] * self.wheel_period / self.dt
        return max(100, int(math.ceil(exact / 50 - 1e-9)) * 50)

    @property
    def trace_steps(self) -> int:
        """Steps per row of shear_trace.dat (a fifth of a chunk, whole tens): the trend test's resolution.

        Chunk boundaries are trace rows, so a deck that starts at one (an extra chunk, a resumed shear) loses no row.
        """
        return self.steady_chunk_steps // 5

    @property
    def shear_min_steps(self) -> int:
        """Steps sheared before the first steady-state check (a whole number of chunks)."""
        chunk = self.steady_chunk_steps
        return max(1, int(math.ceil(self._steps(self.config["protocol"]["shear_revolutions"]) / chunk))) * chunk

    @property
    def shear_max_chunks(self) -> int:
        """Chunks after the minimum before giving up."""
        extra = self._steps(self.config["protocol"]["max_shear_revolutions"]) - self.shear_min_steps
        return max(2, int(math.ceil(extra / self.steady_chunk_steps)))

    @property
    def shear_steps(self) -> int:
        """Minimum shear steps (the stage stops between this and shear_max_steps, when steady)."""
        return self.shear_min_steps

    @property
    def shear_max_steps(self) -> int:
        """Most shear steps: shear_min_steps plus shear_max_chunks chunks (the stage stops there, steady or not)."""
        return self.shear_min_steps + self.shear_max_chunks * self.steady_chunk_steps

    def _every(self, seconds: float) -> int:
        """Steps between outputs every `seconds` paper seconds, as a multiple of the frame interval (0 = off)."""
        if seconds <= 0:
            return 0
        return max(1, int(round(seconds / self.frame_dt))) * self.frame_every

    @property
    def contact_every(self) -> int:
        """Steps between production's contact-force dumps: output.contact_dt_s (paper s) in whole
        frames; 0 = off."""
        return self._every(self.config["output"]["contact_dt_s"])

    @property
    def restart_every(self) -> int:
        """Steps between production's restart files: output.restart_dt_s (paper s) in whole frames;
        0 = off."""
        return self._every(self.config["output"]["restart_dt_s"])

    def stage_end_step(self, stage: str) -> int:
        """The timestep at which a stage's last run ends.

        Shear and production start their clocks at 0; shear ends anywhere from this minimum to shear_max_steps
        (when steady).

        Parameters
        ----------
        stage : str
            prepare, shear or produce.

        Returns
        -------
        int
            The stage's final timestep, in steps (shear: its minimum).
        """
        p = self.config["protocol"]
        prepared = p["grow_steps"] + p["relax_steps"]
        return {"prepare": prepared, "shear": self.shear_min_steps, "produce": self.production_steps}[stage]

    def physics(self) -> dict:
        """Which optional physics the scene turns on.

        The measured effect of each is in benchmarks/results/ (dem_from_state.md, physics_off.md).

        Returns
        -------
        dict of str to str
            By name: normal contact (model, kn in sim units, pair style); base friction and rolling resistance
            ("off", or "on" with the coefficient, dimensionless); wall roughness (always on: tooth diameter and
            gap in d, friction).
        """
        c, w = self.config["contact"], self.config["walls"]
        return {
            "normal contact": (f"{c['model']}, kn {c['kn']:g} "
                               f"({'pair granular' if c['pair_style'] == 'granular' else 'gran/hooke/history'})"),
            "base friction": (f"on (mu_b = {c['base_friction']:g}"
                              + (f", static, stick {c.get('base_stick_length', 1e-4):g} d)"
                                 if c.get("base_law") == "static" else ")")) if c["base_friction"] > 0 else "off",
            "rolling resistance": f"on (mu_r = {c['rolling_friction']:g})" if c["rolling_friction"] > 0 else "off",
            "wall roughness": (f"on (glued teeth of {w['tooth_diameter']:g} d, gap {w['tooth_gap']:g} d, "
                               f"friction {c['friction']:g})"),
        }

    def summary(self) -> dict:
        """Numbers worth reporting, JSON-ready (written as scene.json's "derived").

        Returns
        -------
        dict
            Counts; d_small, d_large in d; area fractions; contact_time, dt, wheel_period in sim time;
            wheel_angular_speed in rad per sim time; paper_v0_d_per_s in d/s; paper_seconds_per_sim_time;
            frame_dt_s in paper s; step counts (frame_every, production, shear min/max, chunk, contact and
            restart intervals, stage_end_step per stage).
        """
        return {
            "n_flow": self.n_flow, "n_small": self.n_small, "n_large": self.n_large,
            "n_wheel_teeth": self.n_wheel, "n_ring_teeth": self.n_ring,
            "n_wheel_backing": self.n_wheel_backing, "n_ring_backing": self.n_ring_backing, "n_atoms": self.n_atoms,
            "d_small": self.d_small, "d_large": self.d_large,
            "area_fraction_target": self.config["grains"]["area_fraction"], "area_fraction_built": self.area_fraction,
            "contact_time": self.contact_time, "dt": self.dt, "wheel_period": self.wheel_period,
            "wheel_angular_speed": 2 * math.pi / self.wheel_period,
            "paper_v0_d_per_s": self.paper_v0, "paper_seconds_per_sim_time": self.paper_seconds_per_sim_time,
            "frame_every": self.frame_every, "frame_dt_s": self.frame_dt,
            "production_frames": self.production_frames, "production_steps": self.production_steps,
            "shear_min_steps": self.shear_min_steps, "shear_max_steps": self.shear_max_steps,
            "steady_chunk_steps": self.steady_chunk_steps,
            "contact_every": self.contact_every, "restart_every": self.restart_every,
            "stage_end_step": {st: self.stage_end_step(st) for st in ("prepare", "shear", "produce")},
        }
