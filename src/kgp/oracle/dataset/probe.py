"""Reading a file once in a child process first, so that a damaged file cannot hang the command.

Some damaged HDF5 files send libhdf5 into an endless loop inside one call, with the GIL held;
only a child process can be stopped then (:func:`probe`).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from kgp.errors import FormatError

#: Longest a file may keep the HDF5 library busy before it is refused as damaged [s], plus 1 s per 50 MB
#: (``KGP_HDF5_DEADLINE_S`` overrides it).
READ_DEADLINE_S = 20.0


#: What the probe of a multi-threaded process runs in a fresh interpreter: every attribute and dataset read once.
_PROBE = """
import sys, h5py
budget = int(sys.argv[2])
def touch(node):
    for key in node.attrs:
        node.attrs[key]
def visit(name, node):
    touch(node)
    if isinstance(node, h5py.Dataset) and node.shape is not None and node.size * node.dtype.itemsize <= budget:
        node[()]
with h5py.File(sys.argv[1], "r") as f:
    touch(f)
    f.visititems(visit)
"""


def probe(path: Path, read: Callable[[Path], object]) -> None:
    """Read ``path`` once in a child process (with ``read``, or h5py alone), and refuse it if the child hangs or crashes.

    Some damaged files (a few flipped bytes were enough) send libhdf5 into an
    endless loop inside one call, with the GIL held: no thread, timer or signal
    handler of this process could stop it, and the command would never return.
    A child can be killed. A single-threaded process forks (cheap: copy on write;
    the file is then read twice, well under a second for kgp's datasets); a
    process with other threads (Ray's, torch's) must not fork, as a child of it
    may crash or deadlock on a lock another thread held, so it starts a fresh
    interpreter that only reads the file with h5py (about 0.3 s).
    """
    import signal
    import subprocess
    import sys
    import time

    deadline = float(os.environ.get("KGP_HDF5_DEADLINE_S", READ_DEADLINE_S)) + path.stat().st_size / 50e6
    try:
        threads = len(os.listdir("/proc/self/task"))
    except OSError:
        threads = 2  # not Linux: take the safe road
    if hasattr(os, "fork") and threads == 1:
        pid = os.fork()
        if pid == 0:  # the child: read, report nothing (the parent reads again and reports), leave at once
            code = 0
            try:
                read(path)
            except BaseException:  # noqa: BLE001 - any failure is the parent's to report; the child only exits
                code = 3
            os._exit(code)
    else:
        budget = str(path.stat().st_size + (1 << 20))
        proc = subprocess.Popen([sys.executable, "-c", _PROBE, str(path), budget], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            proc.wait(timeout=deadline)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise FormatError(f"{path}: the HDF5 library did not finish reading it in {deadline:.0f} s; the file is damaged") from None
        if proc.returncode < 0:
            raise FormatError(f"{path}: the HDF5 library crashed reading it (signal {-proc.returncode}); the file is damaged")
        return
    stop = time.monotonic() + deadline
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            if os.WIFSIGNALED(status):
                raise FormatError(f"{path}: the HDF5 library crashed reading it (signal {os.WTERMSIG(status)}); the file is damaged")
            return
        if time.monotonic() > stop:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise FormatError(f"{path}: the HDF5 library did not finish reading it in {deadline:.0f} s; the file is damaged")
        time.sleep(0.005)
