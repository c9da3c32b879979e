"""Reading a number out of parsed YAML or JSON, the one way every file reader of kgp does it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def as_number(value: Any) -> float | None:
    """``value`` as a float if it is a number (int, float or a numpy scalar; not a bool), else None.

    An integer too large for a float reads as ``inf`` or ``-inf`` (so the caller's finiteness or range
    check refuses it in its own words); NaN and infinities are returned as they are.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        return None
    try:
        return float(value)
    except OverflowError:  # an integer beyond the float range
        return math.inf if value > 0 else -math.inf
