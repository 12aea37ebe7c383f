"""The registry of the report's figures: one FigureSpec per figure of Utter & Behringer (2004), in the paper's order.

A spec says which function draws it (into the axes `draw` makes for it, or into its own Figure for the force-network
and event figures of figures/network.py), its caption and its panel layout; the PNG name follows from the
paper's LaTeX label (fig02_VvsR.png, ...).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..paper import FIGURE_LABELS
from . import angles, diffusion, msd, profile, walk
from . import network as NP
from ._style import STYLE, new_figure


@dataclass(frozen=True)
class FigureSpec:
    """One paper figure of the report: its number, drawing function, caption and panel layout.

    Parameters
    ----------
    number : int
        The paper's figure number (1-20).
    func : callable
        The function that draws it.
    caption : str
        The report's caption.
    panels : tuple
        (ncols, nrows) of the axes `draw` makes.
    size : tuple
        (w, h) of each panel, in inches.
    sharex : bool
        Whether the panels share the x axis.
    own_figure : bool
        The function returns its own matplotlib Figure instead of drawing into given axes.
    """

    number: int
    func: Callable
    caption: str
    panels: tuple = (1, 1)
    size: tuple = (6.4, 4.4)
    sharex: bool = False
    own_figure: bool = False

    @property
    def label(self) -> str:
        """The paper's LaTeX label, e.g. 'VvsR'."""
        return FIGURE_LABELS[self.number]

    @property
    def png(self) -> str:
        """The PNG file name the report writes, e.g. 'fig02_VvsR.png'."""
        return f"fig{self.number:02d}_{self.label.replace('-', '_')}.png"

    @property
    def name(self) -> str:
        """The drawing function's name, e.g. 'velocity_profile'."""
        return self.func.__name__


FIGURES = [
    FigureSpec(1, profile.cell_snapshot, "The simulated cell: wheel, ring and grains, coloured by mean speed",
               size=(6.4, 6.0)),
    FigureSpec(2, profile.velocity_profile, "v_θ(r)/V0, linear and log, with exponential and gaussian fits (r < 7.5 d)",
               panels=(2, 1), size=(5.6, 4.4)),
    FigureSpec(3, profile.velocity_profiles_by_frame_rate,
               "v_θ(r) per frame rate and the resolvable-velocity window (Eq. 9)", panels=(2, 1), size=(5.6, 4.6)),
    FigureSpec(4, msd.msd_in_band, "MSD vs t for 2 < r < 3 d with linear fits for t < 30 s", size=(6.4, 4.6)),
    FigureSpec(5, msd.velocity_autocorrelation, "Velocity autocorrelation for 2 < r < 3 d and its running integral",
               panels=(2, 1), size=(5.6, 4.4)),
    FigureSpec(6, msd.msd_by_layer, "MSDs for every initial-r bin, linear axes", panels=(1, 2), size=(7.0, 3.6),
               sharex=True),
    FigureSpec(7, msd.msd_by_layer_log, "MSDs for every initial-r bin, log-log, slope-1 line", panels=(1, 2),
               size=(7.0, 3.6), sharex=True),
    FigureSpec(8, diffusion.d_vs_shear_rate, "D vs local shear rate (one run)", size=(6.4, 4.8)),
    FigureSpec(9, diffusion.d_vs_shear_rate_all_runs, "D and D/γ̇ vs γ̇ for every run given (r > 2 d)",
               panels=(2, 1), size=(5.6, 4.6)),
    FigureSpec(10, diffusion.d_rt_profile, "Off-diagonal D_rθ(r)"),
    FigureSpec(11, walk.walk_msd_over_data, "Random-walk MSDs (measured v(r)) over the data", panels=(1, 2),
               size=(7.0, 3.6), sharex=True),
    FigureSpec(12, walk.d_profile_data_and_walk, "D(r): data vs random walk", size=(6.4, 4.6)),
    FigureSpec(13, NP.stress_chain_images, "Force chains and their mean orientation", own_figure=True),
    FigureSpec(14, angles.d_phiphi_vs_angle, "D_φφ(φ) per bin with its minimum", size=(6.4, 4.6)),
    FigureSpec(15, angles.phi_min_profile, "φ_min(r) (one run) against the force-chain angle"),
    FigureSpec(16, angles.phi_min_all_runs, "φ_min(r) for every run given and for the random walk", size=(6.8, 4.6)),
    FigureSpec(17, diffusion.green_kubo_vs_msd, "Green–Kubo D_rr, D_θθ vs MSD-slope D", size=(6.4, 4.6)),
    FigureSpec(18, diffusion.d_rt_cross_correlation, "D_rθ from the velocity cross-correlation, MSD slopes and the walk",
               size=(6.4, 4.6)),
    FigureSpec(19, NP.band_edge_trajectories, "Lévy-like trajectories at the band's edge", own_figure=True),
    FigureSpec(20, NP.vortex_window, "Transient vortices in 25 s of trajectories", own_figure=True),
]


def draw(spec: FigureSpec, *args, **kw):
    """The Figure of `spec`, drawn with the project's style.

    Parameters
    ----------
    spec : FigureSpec
        The figure to draw.
    *args : tuple
        The function's inputs: the run (RunData), or the list of runs for Figs. 3, 9, 16.
    **kw : dict
        Further keyword arguments of the drawing function.

    Returns
    -------
    matplotlib.figure.Figure
        The drawn figure.

    Raises
    ------
    FigureUnavailable
        When the function's inputs are missing (and whatever else the function raises).
    """
    import matplotlib
    import matplotlib.pyplot as plt

    with matplotlib.rc_context(STYLE):
        if spec.own_figure:
            return spec.func(*args, **kw)
        fig, axs = new_figure(*spec.panels, w=spec.size[0], h=spec.size[1], sharex=spec.sharex)
        try:
            if spec.panels == (1, 1):
                spec.func(*args, ax=axs[0, 0], **kw)
            else:
                spec.func(*args, axs=axs, **kw)
        except BaseException:
            plt.close(fig)
            raise
    return fig
