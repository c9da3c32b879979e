"""Format tags and key names of every file kgp reads or writes.

The formats themselves are described once, in docs/formats.md; code refers to
the names here so that a renamed key is renamed everywhere.
"""

from __future__ import annotations

# --- workspace YAML -------------------------------------------------------------
WORKSPACE_FORMAT = "kgp-workspace/1"
WORKSPACE_KEYS = ("format", "name", "robot", "base", "obstacles")
BOX_KEYS = ("name", "center", "size", "rpy")
BOX_REQUIRED = ("name", "center", "size")
