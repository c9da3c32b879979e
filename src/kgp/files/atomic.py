"""Atomic file writes: a reader sees the old file or the new one, never half of one."""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_destination(path: str | os.PathLike, what: str = "") -> None:
    """Refuse (:class:`kgp.errors.OutputError`, one line) an output ``path`` that exists and is not a regular
    file (a device, a FIFO, a socket, a directory): kgp writes only regular files or new paths, so that a
    rename never replaces ``/dev/null`` or a folder. ``what`` names the option ("--out") in the message."""
    from kgp.errors import OutputError
    from kgp.files.reading import kind_of

    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return
    except OSError as exc:  # a file where a folder of the path should be, a loop of links
        raise OutputError(f"cannot write {(what + ' ') if what else ''}{path}: {exc.strerror or exc.__class__.__name__}") from None
    if not stat.S_ISREG(mode):
        raise OutputError(f"{(what + ' ') if what else ''}{path} is {kind_of(mode)}; kgp writes its outputs only to "
                          "regular files or new paths")


def _temporary(path: Path) -> Path:
    """A new, empty temporary file beside ``path`` (hidden, same suffix, so writers that read it see the format)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem[:64]}.", suffix=f".tmp{path.suffix[:16]}", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def _commit(tmp: Path, path: Path) -> None:
    with open(tmp, "rb+") as handle:
        os.fsync(handle.fileno())
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
    check_destination(path)  # still nothing but a regular file there, just before the rename
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    The caller writes the whole file to the yielded path (with any library);
    if the block raises, the temporary file is removed and ``path`` is untouched.
    ``path`` must be a regular file or a new path (:func:`check_destination`); an
    operating-system error (an unwritable folder, a full disk) is an
    :class:`kgp.errors.OutputError` naming ``path``, never the temporary file.
    """
    with staged_outputs([path]) as (tmp,):
        yield tmp


@contextlib.contextmanager
def staged_outputs(paths):
    """Every output of one command written together: yields one temporary path per entry of ``paths``
    (beside it, same suffix); when the block ends without an error each is renamed over its output, in order;
    on an error none is, and every temporary file is removed, so a command never leaves half its outputs.

    Raises:
        OutputError: an output is not a regular file or a new path, or cannot be written (names the output).
    """
    from kgp.errors import OutputError

    paths = [Path(p) for p in paths]
    temporaries: list[Path] = []
    current = ", ".join(map(str, paths))  # while the block writes: any of them
    try:
        for path in paths:
            current = path
            check_destination(path)
            temporaries.append(_temporary(path))
        current = ", ".join(map(str, paths))
        yield tuple(temporaries)
        for tmp, path in zip(temporaries, paths):
            current = path
            _commit(tmp, path)
    except OSError as exc:
        raise OutputError(f"cannot write {current}: {exc.strerror or exc.__class__.__name__}") from None
    finally:
        for tmp in temporaries:
            tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def lock_path(target: str | os.PathLike, folder: bool) -> Path:
    """The lock file of an output: ``<target>.lock`` beside a file, ``<target>/.kgp.lock`` inside a folder."""
    target = Path(target)
    return target / ".kgp.lock" if folder else target.with_name(target.name + ".lock")


@contextlib.contextmanager
def output_lock(target: str | os.PathLike, folder: bool = False):
    """Hold an exclusive lock on the output ``target`` (a file, or a ``folder``) for the block.

    A second kgp process writing the same output is refused at once with
    :class:`kgp.errors.OutputBusyError` naming the holder's pid, so two runs never
    interleave their journals or overwrite each other's results. The lock is an
    ``flock`` on a small file holding the pid: the kernel drops it when the holder
    exits, even by ``kill -9``, so a crash leaves no stale lock behind (only the
    small file, which the next run takes over and removes). A ``target`` that
    cannot be written (a file where a folder is wanted, a read-only folder) fails
    here, before any work, with :class:`kgp.errors.InputError`.
    """
    import fcntl  # POSIX only, like the rest of kgp's process handling

    from kgp.errors import InputError, OutputBusyError

    target = Path(target)
    if not folder:
        check_destination(target, "--out")  # a device or a FIFO is refused before its lock file is made beside it
    lock = lock_path(target, folder)
    created = folder and not target.exists()  # removed again if the run leaves it empty
    try:
        (target if folder else target.parent).mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise OutputBusyError(
                    f"{target} is being written by another kgp process (pid {holder}); "
                    "wait for it to finish, or choose another --out"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(lock).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a file the previous holder unlinked while we waited to open it
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
    except OSError as exc:  # a file in the way, a read-only folder, a full disk
        raise InputError(f"cannot write {target}: {exc.strerror or exc.__class__.__name__}") from None
    try:
        yield lock
    finally:
        try:
            lock.unlink(missing_ok=True)  # while still holding it: see the inode check above
        finally:
            os.close(fd)
        if created:
            with contextlib.suppress(OSError):  # not empty: the run wrote something
                target.rmdir()
