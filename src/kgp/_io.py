"""Atomic file writes: a reader sees the old file or the new one, never half of one."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    The caller writes the whole file to the yielded path (with any library);
    if the block raises, the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
    import fcntl  # noqa: PLC0415 - POSIX only, like the rest of kgp's process handling

    from kgp.errors import InputError, OutputBusyError  # noqa: PLC0415

    target = Path(target)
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
