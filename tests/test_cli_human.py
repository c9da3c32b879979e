"""``kgp human new`` and ``kgp human show`` end to end, and their bad input."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from conftest import SHIPPED
from kgp.human import read_motion_csv, segment_lengths

WS = str(SHIPPED / "train" / "ws01.yaml")


def kgp(*args: str, cwd=None) -> subprocess.CompletedProcess:
    """The real console entry point, in a subprocess (~3 s of imports each)."""
    return subprocess.run([sys.executable, "-m", "kgp", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.fixture
def kgp_here(capfd, monkeypatch):
    """The same CLI in this process (``kgp.cli._run``, what ``main`` calls): fast, for the many small cases."""
    from kgp.cli import _run

    def run(*args: str, cwd=None) -> subprocess.CompletedProcess:
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capfd.readouterr()
        code = _run(list(args))
        out, err = capfd.readouterr()
        return subprocess.CompletedProcess(list(args), code, out, err)

    return run


def test_new_then_show(tmp_path, kgp_here):
    motion = tmp_path / "motion.csv"
    result = kgp("human", "new", "--workspace", WS, "--seed", "2", "--duration", "3", "--out", str(motion))
    assert result.returncode == 0, result.stderr
    assert "default worker" in " ".join(result.stdout.split())  # rich wraps long lines
    loaded = read_motion_csv(motion)
    assert len(loaded) == 91 and loaded.duration == pytest.approx(3.0)
    assert segment_lengths(loaded.joints) == pytest.approx(segment_lengths(loaded.joints[:1]).repeat(91, axis=0))

    gif = tmp_path / "arm.gif"
    result = kgp_here("human", "show", str(motion), "--workspace", WS, "--out", str(gif), "--fps", "2", "--max-frames", "4",
                 "--width", "64", "--height", "48", "--robot-config", "0,-90,90,-90,-90,0", "--degrees")
    assert result.returncode == 0, result.stderr
    assert gif.read_bytes()[:6] == b"GIF89a" and "4 frames" in " ".join(result.stdout.split())

    result = kgp_here("human", "new", "--workspace", WS, "--duration", "3", "--out", str(motion))
    assert result.returncode == 2 and "--force" in result.stderr


def test_the_workspace_human_section_gives_the_arm_and_the_motion(tmp_path, kgp_here):
    motion = tmp_path / "m.csv"
    data = yaml.safe_load(open(WS))
    data["format"] = "kgp-workspace/2"
    data["human"] = {"shoulder": [0.0, 0.85, 0.45], "upper_arm": 0.32}
    (tmp_path / "w.yaml").write_text(yaml.safe_dump(data))
    result = kgp_here("human", "new", "-w", str(tmp_path / "w.yaml"), "--duration", "2", "--out", str(motion))
    assert result.returncode == 0, result.stderr
    assert "from the workspace" in " ".join(result.stdout.split())  # rich wraps long lines
    assert segment_lengths(read_motion_csv(motion).joints)[:, 0] == pytest.approx(0.32)
    data["human"]["motion"] = "m.csv"
    (tmp_path / "w.yaml").write_text(yaml.safe_dump(data))
    result = kgp_here("human", "show", "-w", str(tmp_path / "w.yaml"), "--out", str(tmp_path / "a.gif"), "--fps", "1",
                 "--width", "32", "--height", "24")
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["human", "new", "--workspace", "missing.yaml", "--out", "m.csv"], "no such workspace file"),
        (["human", "new", "--workspace", WS, "--out", "m.csv", "--rate", "10"], "--rate"),
        (["human", "show", "bad.csv", "--workspace", WS], "line 1: header must be exactly t,shoulder_x"),
        (["human", "show", "--workspace", WS], "has no human.motion"),
        (["human", "show", "good.csv", "--workspace", WS, "--robot-config", "1,2"], "6 joint values"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, kgp_here, args, needle):
    (tmp_path / "bad.csv").write_text("time,x\n0,1\n")
    (tmp_path / "good.csv").write_text("t,shoulder_x,shoulder_y,shoulder_z,elbow_x,elbow_y,elbow_z,wrist_x,wrist_y,wrist_z,hand_x,hand_y,hand_z\n"
                                       "0,0,0,1,0,0,0.7,0,0,0.43,0,0,0.24\n")
    result = kgp_here(*args, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert needle in result.stderr
    if "--rate" not in args:
        assert len(result.stderr.strip().splitlines()) == 1
