"""Models of granular shear diffusion: Eqs. 2-4 (uniform shear), the paper's random walk (section IV),
and a deterministic solver of the Fokker-Planck moment equations with a reflecting wheel.

Units throughout: r, x in mean grain diameters d; t in paper seconds; v in d/s; D in d^2/s.
"""
from .calibrate import fit_step_constants, model_diffusivity
from .diffusivity_tables import table_diffusivity
from .fields import Fields, paper_walk_fields, uniform_shear_fields
from .moment_solver import solve_moments
from .random_walk import MSD_COLUMNS, random_walk
from .shear_moments import fit_uniform_shear, naive_diffusivity, uniform_shear_moments
from .velocity_profiles import table_profile

__all__ = ["Fields", "paper_walk_fields", "uniform_shear_fields", "table_profile", "table_diffusivity",
           "uniform_shear_moments", "fit_uniform_shear", "naive_diffusivity", "random_walk", "MSD_COLUMNS",
           "solve_moments", "model_diffusivity", "fit_step_constants"]
