"""The Backend protocol is the whole seam between the checker and a backend (issue #24, item 5): every registered
backend implements all of it, declares what it offers (``certified``, ``kernels()``), the checker reads nothing
else of a backend, and a third backend is one class and one line of ``kgp.backends.REGISTRY``."""

from __future__ import annotations

import ast
import inspect

import numpy as np
import pytest

import kgp.collision
from kgp.backends import BACKENDS, REGISTRY, Backend, Kernels, backend_class
from kgp.backends.bullet import PybulletBackend
from kgp.backends.fast import FastBackend
from kgp.collision import CollisionChecker, check_motion_check
from kgp.errors import InputError
from kgp.robot import UR5E


def _members(protocol) -> set[str]:
    return {name for name in vars(protocol) if not name.startswith("_")} | set(protocol.__annotations__)


class Twin(FastBackend):
    """A third backend: the fast one under another name (certified, with kernels)."""

    name = "twin"


class Reference(PybulletBackend):
    """A fourth: pybullet under another name (neither certified nor compiled)."""

    name = "reference"


@pytest.fixture
def more_backends(monkeypatch):
    monkeypatch.setitem(REGISTRY, "twin", (__name__, "Twin", "the fast one again"))
    monkeypatch.setitem(REGISTRY, "reference", (__name__, "Reference", "pybullet again"))


@pytest.mark.parametrize("name", BACKENDS)
def test_every_backend_implements_the_whole_protocol(name):
    cls = backend_class(name)
    missing = {member for member in _members(Backend) if not hasattr(cls, member)}
    assert not missing and cls.name == name and isinstance(cls.certified, bool)


def test_each_backend_declares_what_it_offers(make_workspace):
    workspace = make_workspace()
    with CollisionChecker(workspace, backend="fast") as fast, CollisionChecker(workspace, backend="pybullet") as bullet:
        kernels = fast._backend.kernels()  # the declaration itself
        assert kernels is not None and all(hasattr(kernels, member) for member in _members(Kernels))
        assert bullet._backend.kernels() is None
        assert fast.kernel_scene() is not None and bullet.kernel_scene() is None
    assert FastBackend.certified and not PybulletBackend.certified


def test_the_checker_probes_no_backend_for_what_it_has():
    """No ``getattr``/``hasattr`` on the backend in kgp.collision: what a backend offers, it declares."""
    tree = ast.parse(inspect.getsource(kgp.collision))
    probes = [ast.unparse(node) for node in ast.walk(tree) if isinstance(node, ast.Call)
              and isinstance(node.func, ast.Name) and node.func.id in ("getattr", "hasattr")
              and "backend" in ast.unparse(node.args[0]) + ast.unparse(node.args[1])]
    allowed = {"getattr(self, '_backend', None)"}  # __del__ after a failed __init__: the checker's own state
    assert set(probes) <= allowed, probes


def test_a_third_backend_is_one_class_and_one_registry_line(more_backends, make_workspace, rng):
    """Registered, the twin gets the compiled paths and certified checks, the reference neither, with no other edit."""
    workspace = make_workspace()
    qs = UR5E.sample(rng, 300)
    with CollisionChecker(workspace, backend="fast", motion_check="certified") as fast, \
            CollisionChecker(workspace, backend="twin", motion_check="certified") as twin, \
            CollisionChecker(workspace, backend="reference") as reference, \
            CollisionChecker(workspace, backend="pybullet") as bullet:
        assert twin.backend == "twin" and twin.kernel_scene() is None  # certified: no sampled kernels handed out
        assert np.array_equal(fast.is_valid_batch(qs), twin.is_valid_batch(qs))
        assert [fast.is_valid(q) for q in qs[:50]] == [twin.is_valid(q) for q in qs[:50]]
        motions = list(zip(qs[:40], qs[1:41]))
        assert [fast.is_motion_valid(a, b) for a, b in motions] == [twin.is_motion_valid(a, b) for a, b in motions]
        assert reference.kernel_scene() is None
        assert np.array_equal(reference.is_valid_batch(qs), bullet.is_valid_batch(qs))
    assert check_motion_check("certified", "twin") == "certified"
    with pytest.raises(InputError, match="certified with the fast or twin checker"):
        check_motion_check("certified", "reference")


def test_the_help_lists_the_registered_backends(more_backends):
    from kgp.backends import backend_help

    assert backend_help() == ("fast (exact distances, numba), pybullet (the reference), twin (the fast one again) "
                              "or reference (pybullet again)")


def test_the_cli_backend_option_says_the_registry():
    import typing

    from kgp.backends import backend_help
    from kgp.cli._common import Backend

    option = typing.get_args(Backend)[1]
    assert option.help == f"Collision checker backend: {backend_help()} (--checker: its old name, kept)."
    assert (option.default, *option.param_decls) == ("--backend", "--checker")  # in Annotated, the first name is typer's default


def test_an_unknown_backend_is_refused_naming_the_registered_ones():
    with pytest.raises(InputError, match="allowed: fast, pybullet"):
        backend_class("bullet")
    with pytest.raises(InputError, match="motion check 'certified' with the 'bullet' checker"):
        check_motion_check("certified", "bullet")
