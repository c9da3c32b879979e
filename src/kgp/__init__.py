"""kgp: KG-Planner, knowledge-informed graph neural motion planning for the UR5e.

The package follows the pipeline, each stage reading and writing files:

    workspace (YAML) -> collision -> oracle (HDF5) -> graph -> model -> train (checkpoint)
                                                              -> planner (path JSON) -> bench (report)
"""

__version__ = "0.1.0.dev0"

from kgp.errors import KgpError

__all__ = ["KgpError", "__version__"]
