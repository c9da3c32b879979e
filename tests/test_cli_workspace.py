"""``kgp workspace`` end to end, and how the CLI treats bad input."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import SHIPPED
from kgp.world.workspace import load_workspace


def kgp(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_new_check_show(tmp_path):
    target = tmp_path / "cell.yaml"
    result = kgp("workspace", "new", str(target), "--seed", "3")
    assert result.returncode == 0, result.stderr
    workspace = load_workspace(target)
    assert workspace.name == "cell" and len(workspace.obstacles) == 5
    result = kgp("workspace", "check", str(target), "--samples", "200", "--pairs", "20")
    assert result.returncode == 0 and "cell" in result.stdout
    png = tmp_path / "cell.png"
    result = kgp("workspace", "show", str(target), "--out", str(png), "--config", "0,-90,90,0,0,0", "--degrees", "--width", "96", "--height", "72")
    assert result.returncode == 0, result.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_random_template(tmp_path):
    assert kgp("workspace", "new", str(tmp_path / "r.yaml"), "--template", "random", "--seed", "1").returncode == 0
    assert len(load_workspace(tmp_path / "r.yaml").obstacles) == 5


def test_nothing_is_overwritten_without_force(tmp_path):
    target = tmp_path / "cell.yaml"
    target.write_text("keep me")
    result = kgp("workspace", "new", str(target))
    assert result.returncode == 2 and "--force" in result.stderr
    assert target.read_text() == "keep me"
    assert kgp("workspace", "new", str(target), "--force").returncode == 0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["workspace", "check", "missing.yaml"], "no such workspace file"),
        (["workspace", "new", "x.yaml", "--template", "cave"], "unknown template 'cave'"),
        (["workspace", "show", str(SHIPPED / "train" / "ws01.yaml"), "--config", "1,2,3"], "6 joint values"),
        (["workspace", "show", str(SHIPPED / "train" / "ws01.yaml"), "--config", "9,0,0,0,0,0"], "outside the joint limits"),
        (["workspace", "frobnicate"], "No such command"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, needle):
    result = kgp(*args, cwd=tmp_path)
    assert result.returncode == 2
    assert needle in result.stderr
    assert "Traceback" not in result.stderr


def test_bad_yaml_field_names_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: kgp-workspace/1\nname: x\nobstacles:\n  - {name: b, center: [0, 0], size: [1, 1, 1]}\n")
    result = kgp("workspace", "check", str(bad))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "center" in lines[0]


def test_debug_shows_the_traceback(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "kgp", "workspace", "check", "missing.yaml"],
        capture_output=True, text=True, cwd=tmp_path, env={"KGP_DEBUG": "1", "PATH": "/usr/bin:/bin"},
    )
    assert result.returncode != 0 and "Traceback" in result.stderr


def test_version():
    result = kgp("--version")
    assert result.returncode == 0 and result.stdout.startswith("kgp ")
