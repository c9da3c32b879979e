"""JSON details every file writer of kgp shares."""

from __future__ import annotations

import math


def json_number(value: float | None) -> float | None:
    """``value`` as a JSON number; None (``null``) for a missing, NaN or infinite one, which JSON cannot hold."""
    return None if value is None or not math.isfinite(float(value)) else float(value)
