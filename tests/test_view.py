"""``kgp view`` in a real browser: the page served on a loopback port, loaded by headless Chromium with every other
host unresolvable (the page must work offline), checked from a screenshot (the robot's and the table's colours).

Skips where Chromium or viser is missing; .ci/run installs both (Debian's ``chromium``, the ``view`` extra).
Traffic goes only to 127.0.0.1; the server is stopped with Ctrl-C (SIGINT) at the end, or killed after a bound.
"""

from __future__ import annotations

import colorsys
import importlib.util
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from kgp.files.formats import PATH_FORMAT
from kgp.scenes import make_workspace
from kgp.world.workspace import save_workspace

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_browser = pytest.mark.skipif(CHROMIUM is None or importlib.util.find_spec("viser") is None,
                                   reason="needs Debian's chromium and the view extra (pip install 'kgp[view]')")
WINDOW = (900, 650)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_view(*args: str) -> tuple[subprocess.Popen, list[str]]:
    """``kgp view ARGS`` in the background; its stdout lines are collected as they come."""
    process = subprocess.Popen([sys.executable, "-m", "kgp", "view", *args], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(iter(process.stdout.readline, "")), daemon=True).start()
    return process, lines


def wait_for(lines: list[str], text: str, process: subprocess.Popen, seconds: float) -> str:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        found = [line for line in lines if text in line]
        if found:
            return found[0]
        if process.poll() is not None:
            pytest.fail(f"kgp view exited {process.returncode}: {process.stderr.read()}")
        time.sleep(0.2)
    pytest.fail(f"kgp view printed no {text!r} within {seconds} s")


def screenshot(url: str, out) -> None:
    """Headless Chromium's screenshot of ``url``; every host but 127.0.0.1 fails to resolve (offline)."""
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader",
               "--enable-unsafe-swiftshader", "--no-first-run", "--disable-extensions",
               "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1", f"--window-size={WINDOW[0]},{WINDOW[1]}",
               "--virtual-time-budget=8000", f"--screenshot={out}", url]
    subprocess.run(command, capture_output=True, timeout=240, check=False)


def hue_fraction(image: np.ndarray, hues: tuple[float, float], saturation: tuple[float, float]) -> float:
    """The fraction of pixels (H, W, 3) whose hue [deg] and saturation lie in the given ranges (value over 0.25)."""
    pixels = image.reshape(-1, 3) / 255.0
    hsv = np.array([colorsys.rgb_to_hsv(*p) for p in pixels[:: 7]])
    hue = hsv[:, 0] * 360
    chosen = (hue >= hues[0]) & (hue <= hues[1]) & (hsv[:, 1] >= saturation[0]) & (hsv[:, 1] <= saturation[1]) & (hsv[:, 2] > 0.25)
    return float(chosen.mean())


@needs_browser
@pytest.mark.slow
def test_the_page_draws_the_scene_offline(tmp_path):
    from PIL import Image

    from kgp.viewer.server import OBSTACLE_RGB, ROBOT_RGB

    workspace = tmp_path / "cell.yaml"
    save_workspace(make_workspace("disassembly", 0, name="cell"), workspace)
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"format": PATH_FORMAT, "waypoints": [[0, -1.6, 1.4, -1.2, -1.57, 0], [1.0, -1.2, 1.0, -1.4, -1.57, 0]]}))
    port = free_port()
    process, lines = start_view(str(workspace), str(path), "--port", str(port), "--seconds", "300")
    robot_hue = colorsys.rgb_to_hsv(*(np.array(ROBOT_RGB) / 255))[0] * 360
    wood_hue = colorsys.rgb_to_hsv(*(np.array(OBSTACLE_RGB[0]) / 255))[0] * 360
    found = (0.0, 0.0)
    try:
        url = wait_for(lines, "http://127.0.0.1:", process, 120).split()[2]
        assert url == f"http://127.0.0.1:{port}/"
        for attempt in range(2):  # a loaded machine may shoot before the scene arrives: once more, then fail
            shot = tmp_path / f"page{attempt}.png"
            screenshot(url, shot)
            assert shot.exists(), "chromium wrote no screenshot"
            image = np.asarray(Image.open(shot).convert("RGB"))
            canvas = image[170: WINDOW[1] - 90, : WINDOW[0] - 340]  # left of the control panel, below the notice, above the axes
            found = (hue_fraction(canvas, (robot_hue - 12, robot_hue + 12), (0.3, 1.0)),
                     hue_fraction(canvas, (wood_hue - 8, wood_hue + 8), (0.2, 0.7)))
            if found[0] > 0.005 and found[1] > 0.02:
                break
        process.send_signal(signal.SIGINT)  # Ctrl-C
        assert process.wait(timeout=30) == 130
        assert "kgp: interrupted" in process.stderr.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=10)
    assert found[0] > 0.005, f"no robot in the picture ({found[0]:.4f} of the pixels)"
    assert found[1] > 0.02, f"no table in the picture ({found[1]:.4f} of the pixels)"


def _on_a_taken_port(tmp_path, *command: str) -> tuple[subprocess.CompletedProcess, int]:
    """``kgp COMMAND... --port P`` run while a listening socket holds P on 127.0.0.1; ``{workspace}``
    in ``command`` becomes a disassembly cell's file. (result, P)."""
    workspace = tmp_path / "cell.yaml"
    save_workspace(make_workspace("disassembly", 0, name="cell"), workspace)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        port = holder.getsockname()[1]
        args = [part.format(workspace=workspace) for part in command]
        result = subprocess.run([sys.executable, "-m", "kgp", *args, "--port", str(port)], capture_output=True, text=True,
                                timeout=120)
    return result, port


@needs_browser
def test_a_taken_port_is_refused_in_one_line(tmp_path):
    result, port = _on_a_taken_port(tmp_path, "view", "{workspace}")
    assert result.returncode == 2
    assert result.stderr.strip() == f"kgp: error: port {port} on 127.0.0.1 is in use; give another with --port"


def test_without_the_extra_the_error_names_it(monkeypatch):
    import builtins

    from kgp.errors import ViewerError
    from kgp.viewer.server import import_viser

    real = builtins.__import__

    def refuse(name, *args, **kwargs):
        if name == "viser":
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", refuse)
    with pytest.raises(ViewerError, match=r"pip install 'kgp\[view\]'"):
        import_viser()


def test_commands_that_do_not_view_import_no_viewer():
    code = "import sys, kgp.cli; print(sorted(m for m in sys.modules if m == 'viser' or m.startswith(('kgp.viewer', 'viser.'))))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                            env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


@pytest.mark.skipif(importlib.util.find_spec("viser") is None, reason="needs the view extra")
def test_plan_view_refuses_a_taken_port_before_planning(tmp_path):
    result, port = _on_a_taken_port(tmp_path, "plan", "-w", "{workspace}", "--planner", "rrt", "--view")
    assert result.returncode == 2 and "status" not in result.stdout  # refused before any planning
    assert result.stderr.strip() == f"kgp: error: port {port} on 127.0.0.1 is in use; give another with --port"
