"""The robot is a value handed down (issue #24, item 3): no function of the library picks a robot for its
caller. Every function, method and dataclass of src/kgp (the CLI aside: its ``--robot ur5e`` is the
user's default, resolved once) is inspected; a parameter that names a robot may have no default, save
the few listed below whose default means "none recorded", never a robot."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import kgp
from kgp.robot import SHIPPED, Robot

#: Parameters whose default None means "no robot recorded" (a path file without the line, a trajectory
#: not checked against limits; a training run's ModelConfig, which takes its dataset's robot), not a robot.
NONE_MEANS_UNRECORDED = {
    "kgp.planner.pathfile.path_document",
    "kgp.planner.pathfile.write_path",
    "kgp.trajectory.export.Checked.__init__",
    "kgp.model.config.ModelConfig.__init__",
}
#: Values read from files whose format defines a default robot: none since issue #24's item 3 leftovers
#: (a workspace YAML without ``robot`` is the UR5e: its reader's ``FILE_DEFAULT_ROBOT``, not the value's).
FILE_VALUES: set[str] = set()


def _library_modules():
    for info in pkgutil.walk_packages(kgp.__path__, "kgp."):
        if info.name.startswith("kgp.cli") or info.name in ("kgp.__main__", "kgp.viewer.server"):
            continue
        yield importlib.import_module(info.name)


def _functions(module):
    """(qualified name, function) of every function and method defined in ``module``."""
    for name, value in vars(module).items():
        if getattr(value, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(value):
            yield f"{module.__name__}.{name}", value
        elif inspect.isclass(value):
            for attribute, member in vars(value).items():
                member = member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
                if inspect.isfunction(member):
                    yield f"{module.__name__}.{name}.{attribute}", member


def robot_defaults(modules) -> dict[str, str]:
    """Qualified name -> the defaulted robot parameter, over ``modules``' functions."""
    found = {}
    for module in modules:
        for name, function in _functions(module):
            try:
                parameters = inspect.signature(function).parameters.values()
            except (TypeError, ValueError):
                continue
            for parameter in parameters:
                if "robot" in parameter.name and parameter.default is not inspect.Parameter.empty:
                    found[name] = f"{parameter.name}={parameter.default!r:.40}"
    return found


def test_no_library_function_defaults_its_robot():
    found = robot_defaults(_library_modules())
    wrong = {name: value for name, value in found.items()
             if name not in FILE_VALUES and not (name in NONE_MEANS_UNRECORDED and value.endswith("=None"))}
    assert not wrong, f"library functions that choose a robot for their caller: {wrong}"


def test_the_listed_exceptions_still_exist_and_default_to_no_robot_or_a_file_value():
    found = robot_defaults(_library_modules())
    assert NONE_MEANS_UNRECORDED | FILE_VALUES <= set(found)  # a stale entry would hide nothing, but lie
    assert all(found[name].endswith("=None") for name in NONE_MEANS_UNRECORDED)
    assert "kgp.world.workspace.Workspace.__init__" not in found  # a workspace value names its robot


def test_the_scan_sees_a_defaulted_robot(tmp_path, monkeypatch):
    """The scan is not vacuous: a module with a UR5e default, a Robot default and a None default is caught."""
    (tmp_path / "robotful.py").write_text(
        "from kgp.robot import UR5E\n"
        "def named(q, robot='ur5e'):\n    return q\n"
        "def valued(q, robot=UR5E):\n    return q\n"
        "class Spheres:\n    def centres(self, q, robot=None):\n        return q\n"
        "def handed(q, robot):\n    return q\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    found = robot_defaults([importlib.import_module("robotful")])
    assert set(found) == {"robotful.named", "robotful.valued", "robotful.Spheres.centres"}


def test_shipped_robots_are_named_values():
    assert all(isinstance(robot, Robot) and robot.name == name for name, robot in SHIPPED.items())
