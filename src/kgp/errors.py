"""One root exception; each subclass says what was wrong and what is allowed.

The CLI turns every :class:`KgpError` into one line on stderr and exit code 2
(input errors) or 1 (runtime failures); ``KGP_DEBUG=1`` shows the traceback.
"""

from __future__ import annotations


class KgpError(Exception):
    """Root of every error kgp raises on purpose."""

    exit_code = 1


class InputError(KgpError):
    """Bad input from the user: a file, an option or a value that is not allowed."""

    exit_code = 2


class WorkspaceError(InputError):
    """A workspace file or value is invalid."""


class FormatError(InputError):
    """A file is not of the expected kgp format (wrong tag, truncated, other robot)."""


class ConfigurationError(InputError):
    """A joint configuration is invalid (wrong length, NaN, outside limits, in collision)."""


class FileExistsKgpError(InputError):
    """Refusing to overwrite an existing file without ``--force``."""

    def __init__(self, path) -> None:
        super().__init__(f"{path} exists; pass --force to overwrite it")


class OutputError(InputError):
    """An output cannot be written where it was asked for: not a regular file or a new path, an unwritable
    folder, two outputs of one command on the same file; the message names the user's path."""


class SettingsMismatchError(InputError):
    """An existing output was made with other settings than the ones given now."""


class MotionError(InputError):
    """A human-motion file or value is invalid (header, numbers, times)."""


class TrajectoryError(InputError):
    """A path cannot be timed, or a timing option is not allowed (scales, rate, format)."""


class PoseError(InputError):
    """A tool pose is malformed, out of reach, or has no solution within limits and free of collision."""


#: Most characters of the user's input that an error message repeats.
ECHO_CHARS = 60


def shown(value, limit: int = ECHO_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters, so an error line stays one short line whatever the input."""
    if isinstance(value, (list, tuple)) and len(value) > 8:  # do not build the repr of a huge list
        value = list(value[:8]) + ["..."]
    text = repr(value) if not isinstance(value, str) or len(value) <= 4 * limit else repr(value[: 4 * limit])
    return text if len(text) <= limit else text[: limit - 3] + "..."


class OutputBusyError(InputError):
    """Another kgp process is writing the same output (it holds the output's lock)."""


class ProblemError(InputError):
    """A problem file (``kgp-problem/1``) or value is invalid (its workspace, start, goal, joint names)."""


class SceneError(InputError):
    """A MoveIt planning scene or motion plan request cannot be imported (names the object and what is wrong)."""


class ViewerError(InputError):
    """``kgp view`` cannot serve: the ``view`` extra is missing, or the port is taken (says which and what to do)."""
