"""The one reader of kgp's input files: a regular file, read to at most a cap.

Every text kgp reads (workspace, problem and MoveIt YAML, URDFs, path JSON, motion CSV)
goes through :func:`read_bounded`: a FIFO, a device, a socket or a directory is refused
before a byte is read (``/dev/zero`` never fills memory, a FIFO never hangs the command),
and at most ``cap + 1`` bytes are read whatever ``stat`` says (a file that grows while it
is read, a ``/proc`` file whose size reads as 0). Files that a library opens itself (HDF5
datasets, torch checkpoints) pass :func:`require_regular` first.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from kgp.errors import InputError

#: Longest URDF read [bytes]; the shipped ones take 7-13 kB, a URDF with long link names and
#: comments for a 6-axis arm well under 100 kB (meshes live in their own files, which kgp never reads).
MAX_URDF_BYTES = 1_000_000
#: Longest path JSON read [bytes]: a path holds at most 10,000 waypoints (kgp.planner.pathfile.MAX_WAYPOINTS),
#: about 1.5 MB at full precision as kgp writes them; 50 MB of small numbers took 520 MB and 5 s to parse.
MAX_PATH_JSON_BYTES = 4_000_000
#: Longest motion CSV read [bytes]; kgp writes about 250 bytes a sample, so this is a million samples
#: (nine hours at 30 Hz, 17 minutes at 1 kHz).
MAX_MOTION_CSV_BYTES = 256_000_000

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def kind_of(mode: int) -> str:
    """What a ``st_mode`` that is not a regular file's is, in words ("a FIFO (named pipe)")."""
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def require_regular(path: str | os.PathLike, what: str, error: type[InputError] = InputError) -> None:
    """Refuse ``path`` (``error``, one line) unless it is an existing regular file (a symlink to one counts)."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise error(f"{path}: no such {what} file") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} file: {exc.strerror or exc.__class__.__name__}") from None
    if not stat.S_ISREG(mode):
        raise error(f"{path}: {kind_of(mode)}, not a {what} file; kgp reads regular files only")


def read_bounded(path: str | os.PathLike, cap: int, what: str, error: type[InputError] = InputError) -> bytes:
    """The bytes of the regular file ``path``, refused (``error``, one line naming ``path``) past ``cap`` bytes.

    Anything but a regular file is refused before it is opened, and again after opening
    (``O_NONBLOCK``: a FIFO swapped in between cannot block the open); at most ``cap + 1``
    bytes are read.

    Args:
        what: the kind of file in the message ("workspace", "robot URDF").
    """
    path = Path(path)
    require_regular(path, what, error)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} file: {exc.strerror or exc.__class__.__name__}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise error(f"{path}: {kind_of(info.st_mode)}, not a {what} file; kgp reads regular files only")
        if info.st_size > cap:  # not read at all
            raise error(f"{path}: {info.st_size} bytes; a {what} file holds at most {cap}")
        chunks, total = [], 0
        while total <= cap:
            chunk = os.read(fd, min(1 << 20, cap + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > cap:
            raise error(f"{path}: more than {cap} bytes; a {what} file holds at most {cap}")
        return b"".join(chunks)
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} file: {exc.strerror or exc.__class__.__name__}") from None
    finally:
        os.close(fd)


def read_bounded_text(path: str | os.PathLike, cap: int, what: str, error: type[InputError] = InputError) -> str:
    """:func:`read_bounded` decoded as UTF-8 (refused in one line if it is not)."""
    data = read_bounded(path, cap, what, error)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise error(f"{path}: not UTF-8 text; a {what} file is text") from None
