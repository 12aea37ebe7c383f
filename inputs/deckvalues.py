"""The deck-value whitelist: only numbers and names from fixed sets reach a deck template.

Every value a LAMMPS or LIGGGHTS template uses goes through `checked` before jinja2 sees it: a finite
int/float, a tuple of finite numbers (rendered space-separated, as repr(float)), or a string from
ALLOWED_NAMES[key]. Anything else (free text, NaN, a bool, a list) raises before a deck is written.
"""
from __future__ import annotations

import math
from numbers import Real

from .rundir import RESUME_FILES, SHEAR_RESTARTS
from .scene import FLOW_TYPES

ALLOWED_NAMES = {
    "contact_model": {"hooke", "hertz"},
    "pair_style": {"granular", "classic"},
    "resume_from": {"none", *RESUME_FILES, *SHEAR_RESTARTS},
    "pair_model": {"hooke/stiffness"},  # LIGGGHTS
    "layout": {"grid", "tiled"},
    "base_law": {"regularised", "static"},  # contact.base_law
    "contact_forces": {"normal", "normal_tangential"},  # the contact dump's forces (p1 p2: tangential)
}


def _number(key: str, value):
    if isinstance(value, bool):
        raise TypeError(f"deck value {key} is a bool; decks take numbers or names from fixed sets")
    if not math.isfinite(value):
        raise ValueError(f"deck value {key} = {value} is not finite")
    return value


def checked(values: dict) -> dict:
    """Deck values checked against the whitelist, ready for a template.

    Parameters
    ----------
    values : dict
        Template values by name, in the engine's units (numbers, tuples of numbers, or names).

    Returns
    -------
    dict
        The same keys, numbers unchanged and tuples as space-separated repr(float) strings, plus flow_types
        ("1 2", the flowing atom types).

    Raises
    ------
    TypeError
        A value is a bool.
    ValueError
        A number is not finite, or a value is neither a number nor a name in ALLOWED_NAMES[key].
    """
    out = {}
    for key, value in values.items():
        if isinstance(value, Real):
            out[key] = _number(key, value)
        elif isinstance(value, tuple) and all(isinstance(x, Real) for x in value):
            out[key] = " ".join(repr(float(_number(f"{key}[{i}]", x))) for i, x in enumerate(value))
        elif isinstance(value, str) and value in ALLOWED_NAMES.get(key, ()):
            out[key] = value
        else:
            raise ValueError(f"deck value {key} = {value!r} is neither a number nor one of {sorted(ALLOWED_NAMES.get(key, ()))}")
    out["flow_types"] = " ".join(str(int(t)) for t in FLOW_TYPES)
    return out
