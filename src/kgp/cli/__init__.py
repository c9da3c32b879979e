"""The ``kgp`` command line: a thin layer over the library. Nothing imports it.

:func:`main` turns every known error into one line on stderr and a non-zero
exit (2 for bad input); ``KGP_DEBUG=1`` shows the traceback instead.
"""

from __future__ import annotations

import os
import sys

import typer
import typer.main

from kgp import __version__
from kgp.cli import adapt as adapt_cli
from kgp.cli import aggregate as aggregate_cli
from kgp.cli import bench as bench_cli
from kgp.cli import demo as demo_cli
from kgp.cli import human as human_cli
from kgp.cli import oracle as oracle_cli
from kgp.cli import plan as plan_cli
from kgp.cli import simulate as simulate_cli
from kgp.cli import train as train_cli
from kgp.cli import trajectory as trajectory_cli
from kgp.cli import view as view_cli
from kgp.cli import workspace as workspace_cli

app = typer.Typer(
    rich_markup_mode=None,
    name="kgp",
    help="KG-Planner: knowledge-informed graph neural motion planning for the UR5e.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
app.add_typer(workspace_cli.app, name="workspace")
app.add_typer(human_cli.app, name="human")
app.add_typer(oracle_cli.app, name="oracle")
app.command("train")(train_cli.train)
app.command("aggregate")(aggregate_cli.aggregate)
app.command("adapt")(adapt_cli.adapt)
app.command("plan")(plan_cli.plan)
app.command("trajectory")(trajectory_cli.trajectory)
app.command("simulate")(simulate_cli.simulate)
app.command("demo")(demo_cli.demo)
app.command("bench", cls=bench_cli.BenchCommand)(bench_cli.bench)
app.command("view")(view_cli.view)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"kgp {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """KG-Planner for the UR5e: workspaces, oracle data, training, planning, benchmarks."""


def _click_exceptions():
    """The click exception module typer raises from (recent typer vendors click)."""
    try:
        from typer._click import exceptions
    except ImportError:  # typer that depends on the click package
        from click import exceptions
    return exceptions


#: Longest error line printed [characters]: a message quoting hostile input stays one readable line.
MAX_ERROR_CHARS = 400


def _line(text: str) -> str:
    """``text`` as one line of at most :data:`MAX_ERROR_CHARS` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= MAX_ERROR_CHARS else text[: MAX_ERROR_CHARS - 3] + "..."


_command = None


class _Interrupted(Exception):
    """Ctrl-C inside a command, carried past typer (which would turn it into a silent exit 130)."""


def _carry_interrupts(command):
    """Wrap every command's callback so that KeyboardInterrupt reaches :func:`_run` as :class:`_Interrupted`."""
    callback = getattr(command, "callback", None)
    if callback is not None:
        def wrapped(*args, __callback=callback, **kwargs):
            try:
                return __callback(*args, **kwargs)
            except KeyboardInterrupt:
                raise _Interrupted() from None

        command.callback = wrapped
    for sub in getattr(command, "commands", {}).values():
        _carry_interrupts(sub)
    return command


def _cli():
    """The click command of :data:`app`, built once, with every number option guarded (:mod:`kgp.cli._common`)."""
    global _command
    if _command is None:
        from kgp.cli._common import guard_numbers

        _command = _carry_interrupts(guard_numbers(typer.main.get_command(app)))
    return _command


def _run(argv: list[str] | None) -> int:
    from kgp.errors import KgpError

    click = _click_exceptions()

    debug = os.environ.get("KGP_DEBUG", "") not in ("", "0")
    try:
        result = _cli().main(args=argv, prog_name="kgp", standalone_mode=False)
        return int(result) if isinstance(result, int) else 0
    except typer.Exit as exc:
        return exc.exit_code
    except _Interrupted:
        print("kgp: interrupted", file=sys.stderr)
        return 130
    except click.UsageError as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":  # `kgp` alone: the help text is the answer
            exc.show()
            return exc.exit_code
        where = f" (see `{exc.ctx.command_path} --help`)" if exc.ctx is not None else ""
        print(_line(f"kgp: error: {exc.format_message()}{where}"), file=sys.stderr)
        return exc.exit_code
    except click.ClickException as exc:
        exc.show()
        return exc.exit_code
    except typer.Abort:
        print("kgp: aborted", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("kgp: interrupted", file=sys.stderr)
        return 130
    except KgpError as exc:
        if debug:
            raise
        print(_line(f"kgp: error: {exc}"), file=sys.stderr)
        return exc.exit_code
    except OSError as exc:
        if debug:
            raise
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(_line(f"kgp: error: {exc.strerror or exc}{where}"), file=sys.stderr)
        return 1
    except Exception as exc:  # the one place that catches everything
        if debug:
            raise
        print(_line(f"kgp: internal error: {exc.__class__.__name__}: {exc}") + " (run with KGP_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    code = _run(argv)
    # Free what an interrupted run left in reference cycles (a worker pool's semaphores, via the
    # traceback's frames) while finalizers can still run: os._exit below skips them, and the
    # resource tracker would then print a "leaked semaphore" warning after kgp's last line.
    import gc

    gc.collect()
    # OMPL's nanobind bindings print "leaked ..." lines at interpreter exit; end
    # the process without running that teardown, after flushing what we wrote.
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(code)
