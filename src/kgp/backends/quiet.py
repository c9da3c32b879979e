"""Keep C-level chatter (pybullet's build line, URDF warnings) off the user's terminal.

pybullet and OMPL write straight to file descriptors 1 and 2, bypassing
``sys.stdout``, so JSON or tables on stdout would be corrupted; :func:`quiet`
points those descriptors at /dev/null for the duration of a block.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import threading

_lock = threading.Lock()
try:
    _libc = ctypes.CDLL(None)
except OSError:  # pragma: no cover - not a POSIX libc
    _libc = None


def _flush_all() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, ValueError):
            pass
    if _libc is not None:
        _libc.fflush(None)


@contextlib.contextmanager
def quiet(*fds: int):
    """Redirect file descriptors ``fds`` (default 1 and 2) to /dev/null inside the block."""
    fds = fds or (1, 2)
    with _lock:
        _flush_all()
        saved = {}
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            for fd in fds:
                try:
                    saved[fd] = os.dup(fd)
                except OSError:  # no such descriptor: nothing to hide
                    continue
                os.dup2(devnull, fd)
            yield
        finally:
            _flush_all()
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
            os.close(devnull)


def import_pybullet():
    """Import pybullet without its "pybullet build time" line."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with quiet(1, 2):
        import pybullet

    return pybullet


def exit_quietly(code: int | None) -> None:
    """End the process with ``code`` after flushing, skipping interpreter teardown.

    OMPL's nanobind bindings print ~45 "leaked ..." lines at interpreter exit;
    the CLI (:func:`kgp.cli.main`) and the tools in tools/ end this way so a
    user's terminal stays clean.
    """
    _flush_all()
    os._exit(int(code or 0))
