"""``kgp oracle --workspaces``: counts, files and folders, comma-separated or repeated, in a fixed order."""

from __future__ import annotations

import pytest

from conftest import SHIPPED
from kgp.errors import InputError
from kgp.oracle.run import resolve_workspaces
from kgp.world.workspace import load_workspace, save_workspace


@pytest.fixture
def folder(tmp_path):
    """Three shipped training workspaces written in an order unlike their names', plus a file that is not YAML."""
    made = tmp_path / "cells"
    made.mkdir()
    for name in ("ws03", "ws01", "ws02"):
        save_workspace(load_workspace(SHIPPED / "train" / f"{name}.yaml"), made / f"{name}.yaml")
    (made / "notes.txt").write_text("not a workspace\n")
    return made


def test_a_folder_gives_its_workspaces_in_file_name_order(folder):
    assert [w.name for w in resolve_workspaces([str(folder)])] == ["ws01", "ws02", "ws03"]


def test_a_folder_a_file_list_and_repeated_options_agree(folder):
    files = [str(folder / f"ws0{i}.yaml") for i in (1, 2, 3)]
    by_folder = resolve_workspaces([str(folder)])
    assert [w.to_yaml() for w in resolve_workspaces([",".join(files)])] == [w.to_yaml() for w in by_folder]
    assert [w.to_yaml() for w in resolve_workspaces(files)] == [w.to_yaml() for w in by_folder]


def test_an_empty_folder_and_a_folder_twice_are_refused_in_one_line(folder, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="holds no .yaml workspace"):
        resolve_workspaces([str(empty)])
    with pytest.raises(InputError, match="given twice"):
        resolve_workspaces([str(folder), str(folder / "ws02.yaml")])
