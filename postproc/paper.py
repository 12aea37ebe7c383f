"""Every number of Utter & Behringer, PRE 69, 031308 (2004) that the project compares with, in one place.

Each entry of NUMBERS is a PaperNumber: the value in the project's units (lengths in mean diameters d, times in
seconds of the paper's clock, angles in degrees from r-hat toward theta-hat, D in d^2/s, D/shear rate in d^2),
the paper's own wording (the ``paper_value`` column of the report's numbers.csv), where it is (figure, equation or
section) and the figure's LaTeX label. FIGURE_LABELS maps figure numbers to those labels, in the paper's order.
The report, the figures, ``couette aggregate`` and the random-walk models read their paper values from here.
"""
from __future__ import annotations

from dataclasses import dataclass

#: Figure number -> the paper's LaTeX label (the PNG names of `couette report` are built from these).
FIGURE_LABELS = {
    1: "expt-schematic", 2: "VvsR", 3: "VvsR-1mHzXXs", 4: "TRdff-l2", 5: "autocorr", 6: "Rdff-alllayers",
    7: "Rdff-all-log", 8: "DvsShearRate", 9: "DvsShear-all3-both", 10: "Drt", 11: "simdata", 12: "DvsR-all",
    13: "stress-chains-auto", 14: "diffvsangle", 15: "dffangVSr", 16: "dffangVSr-all", 17: "dff-crr",
    18: "dffRT-crr", 19: "levy", 20: "vortex",
}


@dataclass(frozen=True)
class PaperNumber:
    """One number of the paper, in the project's units, with the paper's wording and where it is stated.

    Parameters
    ----------
    value : float, tuple or None
        The value in project units (d, s, d/s, d^2, d^2/s, degrees; see `units`): a tuple (lo, hi) for a range, None
        when the paper gives only words.
    text : str
        The paper's own wording (the report's paper_value).
    units : str
        The value's units, e.g. "d", "d²", "deg".
    where : str
        Where it is stated: figure, equation or section, e.g. "Fig. 2".
    label : str
        The LaTeX label of its figure ("" for a section or an equation).
    """

    value: float | tuple | None
    text: str
    units: str
    where: str
    label: str = ""


#: One number a line: key | value in project units ("a, b" a range, "a/b" a ratio, "-" words only) | the paper's
#: wording | units | where (figure, equation or section). Lines starting with "#" are headings.
_TABLE = """
# the experiment (§II, §III.A)
n_grains | 40000 | ~40,000 | disks | §II
small_large | 3 | 3 : 1 | n_S/n_L | §II
d_ratio | 0.50/0.42 | 0.50/0.42 = 1.19 | | §II
R_i | 44.6 | 44.6 | d | §II
R_o | 110.9 | 110.9 | d | §II
V0 | 0.28 | 0.28 | d/s | §III.A
wheel_frequencies | 0.1, 10 | 0.1–10 mHz (three rates in Fig. 9) | mHz | §II
transient | 1 | ≥ 1 revolution | wheel revolutions | §II
frame_rate | 7.5 | up to 7.5 (1.08 in Fig. 2) | Hz | §II
frames | 1500 | ~1500 (1080 in Fig. 2) | frames | §II
production | 1 | 1 revolution (Fig. 2 run) | wheel revolutions | §III.A
pixels_per_d | 20 | ~20 px per d | px/d | §II
# velocity profile (Figs. 2, 3; Eq. 9)
exp_a | 1.071 | 1.071 | | Fig. 2
exp_b | 0.521 | 0.521 | 1/d | Fig. 2
gauss_a | 0.925 | 0.925 | | Fig. 2
gauss_b | 0.284 | 0.284 | 1/d | Fig. 2
gauss_c | 0.0534 | 0.0534 | 1/d² | Fig. 2
fit_r_max | 7.5 | r < 7.5 d | d | Fig. 2
tail_b | 1.25 | 1.25 | 1/d | Fig. 3
v_min_resolvable | 5e-5 | 5e-5 (N = 1080, 1.08 Hz) | d/s | Eq. 9
v_max_resolvable | 0.108 | 0.108 (1.08 Hz) | d/s | Eq. 9
band_thickness | 5 | ~5 (paper exp fit: 4.4) | d | §I.A
# MSD and velocity autocorrelation (Figs. 4-7)
fit_window | 5, 30 | 5–30 s | s | Fig. 4
decorrelation_s | 4 | ~4 | s | Fig. 5
r_max_D | 2 | ≈ 2 | d | Fig. 6
# D against shear rate (Figs. 8, 9; §III.B)
k_tt_1mHz | 0.200 | 0.200 | d² | Fig. 8
k_rr_1mHz | 0.108 | 0.108 | d² | Fig. 8
k_tt_all | 0.223 | 0.223 | d² | Fig. 9
k_rr_all | 0.108 | 0.108 | d² | Fig. 9
D_ratio | 2 | ≈ 2 | | Fig. 9
magnitude | 0.1, 0.2 | 0.1–0.2 | d² | §III.B
# off-diagonal D (Figs. 10, 18)
D_rt_over_D_rr | 0.1 | ~0.1 | | Fig. 10
D_rt_sign | - | negative | d²/s | Fig. 10
# random walk (Figs. 11, 12, 16, 18)
c1 | 0.48 | 0.48 | d s^½ | Fig. 11
c2 | 0.66 | 0.66 | d s^½ | Fig. 11
c1_c2 | 0.48, 0.66 | 0.48, 0.66 | d s^½ | Fig. 11
walk_D_ratio | 1.9 | 1.9 | | Fig. 11
walk_near | - | large (walk overestimates) | | Fig. 12
walk_far | - | small (very good agreement) | | Fig. 12
walk_D_rt_sign | - | always positive | d²/s | Fig. 18
walk_phi_min | 0 | ≤ 0 | deg | Fig. 16
# force chains and the angle of minimum diffusivity (Figs. 13-16)
chain_angle | 20, 30 | 20–30 | deg | Fig. 13
phi_min_near | 0 | ≈ 0 | deg | Fig. 15
phi_min_far | 20, 30 | rising toward the chain angle (20–30) | deg | Fig. 15
phi_min_vs_chain | - | φ_min → chain angle | deg | Fig. 15
# Green-Kubo (Figs. 5, 17)
gk_window | 85, 185 | 85–185 s (after a ~5 s transient) | s | Fig. 17
gk_agree | 1 | ≈ 1 (agree) | | Fig. 17
gk_near_tt | - | ≠ 1 for D_θθ only | | Fig. 17
gk_near_rr | 1 | ≈ 1 | | Fig. 17
# Lévy-like flights and vortices (Figs. 19, 20)
levy_alpha | 2, 3 | Lévy needs 2 < α < 3 (paper: too few flights to tell) | | Fig. 19
levy | 4, 5 | r ≈ 4–5 d; trajectories over 1000 s, 5 s smoothing | d | Fig. 19
vortex_rate | - | rare, transient | 1/window | Fig. 20
vortex_size | 10, 20 | 10–20 grains rearranging | grains | Fig. 20
vortex_lifetime | - | transient | s | Fig. 20
vortices | 25 | rare, transient; 25 s windows; 10–20 grains | s | Fig. 20
"""


def _value(text: str):
    if text == "-":
        return None
    if "," in text:
        return tuple(float(x) for x in text.split(","))
    if "/" in text:
        num, den = text.split("/")
        return float(num) / float(den)
    return float(text)


def _parse(table: str) -> dict:
    """NUMBERS from _TABLE: key -> PaperNumber (the figure's LaTeX label looked up in FIGURE_LABELS)."""
    numbers = {}
    for line in table.strip().splitlines():
        if line.startswith("#"):
            continue
        key, val, words, units, where = (x.strip() for x in line.split("|"))
        fig = int(where.split()[1]) if where.startswith("Fig. ") else 0
        numbers[key] = PaperNumber(_value(val), words, units, where, FIGURE_LABELS.get(fig, ""))
    return numbers


NUMBERS: dict[str, PaperNumber] = _parse(_TABLE)


def value(key: str):
    """The paper's value of NUMBERS[key] in project units.

    Parameters
    ----------
    key : str
        A key of NUMBERS, e.g. "exp_b".

    Returns
    -------
    float, tuple or None
        The value in the units of NUMBERS[key].units; a tuple (lo, hi) for a range, None for words only.
    """
    return NUMBERS[key].value


def text(key: str) -> str:
    """The paper's wording of NUMBERS[key] (the numbers table's paper_value).

    Parameters
    ----------
    key : str
        The quantity's key in NUMBERS.

    Returns
    -------
    str
        The wording, e.g. "0.521".
    """
    return NUMBERS[key].text


# The values the models and figures use most, by name (d, s, d/s, d s^1/2, d^2, degrees).
V0 = value("V0")
EXP_FIT = (value("exp_a"), value("exp_b"))  # v/V0 = A exp(-k r), r < 7.5 d
GAUSS_FIT = (value("gauss_a"), value("gauss_b"), value("gauss_c"))  # v/V0 = A exp(-b r - c r^2)
C1, C2 = value("c1"), value("c2")
K_ALL = {"rr": value("k_rr_all"), "tt": value("k_tt_all")}  # Fig. 9: D = k shear rate over all runs
CHAIN_ANGLE = value("chain_angle")
