"""The runner's exceptions: a run that failed (LammpsError) and a run whose physics a check rejects (CheckFailed)."""
from __future__ import annotations


class LammpsError(RuntimeError):
    """A LAMMPS stage that failed or ended early; the message carries LAMMPS's own line."""


class CheckFailed(LammpsError):
    """A stage whose result a physics check rejects: a property of the scene, not of the machine.

    Grains lost or blown up by the stability halt, NaN positions, no contact pressure, not steady when
    required, the inertial-number guard, a packing far above jamming. A missing MPI, a crash or an interrupt
    stay plain LammpsError.
    """
