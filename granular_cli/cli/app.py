"""The ``granular`` command: registers one sub-app per module and maps errors to exit codes.

Heavy libraries (gmsh, matplotlib, trimesh, ezdxf) are imported inside the commands
that need them, so ``granular --help`` stays instant.
"""

from __future__ import annotations

import gc
import signal
import sys

from .. import __version__, one_blas_thread

one_blas_thread()   # before numpy loads; CalculiX runs in its own process with its own (``--threads``)

import typer  # noqa: E402

from ..errors import GranularError  # noqa: E402
from . import bench, deck, design, export, make, materials, packings, scene, simulate, specimen, sweep, verify  # noqa: E402 (one import per command module; each has register(app))

app = typer.Typer(
    name="granular",
    help=(
        "Design pattern-transformable diatomic 2-D soft granular crystals: packings, "
        "transformation pairs and loading angle, specimens, print files, FE decks, simulation.\n\n"
        "Start with:  granular make -o out/   (the paper's P8'->P7' specimen)"
    ),
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=True,
    context_settings={"help_option_names": ["-h", "--help"]},
)

for _module in (make, packings, design, specimen, export, materials, deck, verify, sweep, scene, simulate, bench):  # add command modules here, in the order they should appear in --help
    _module.register(app)


def _version(value: bool):
    if value:
        typer.echo(f"granular {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Show the version and exit."),
):
    """granular command line."""


def _click_exceptions():
    """The click exception module typer uses (recent typer vendors click as typer._click)."""
    try:
        from typer._click import exceptions
    except ImportError:  # older typer: the real click
        from click import exceptions
    return exceptions


def _given_value(exc) -> str:
    """The raw text the user gave for the parameter a BadParameter names (click omits it)."""
    param = getattr(exc, "param", None)
    if param is None or not getattr(param, "opts", None):
        return ""
    argv = sys.argv[1:]
    for i, tok in enumerate(argv):
        for opt in param.opts:
            if tok == opt and i + 1 < len(argv):
                return f" (got {argv[i + 1]!r})"
            if tok.startswith(opt + "="):
                return f" (got {tok[len(opt) + 1:]!r})"
    return ""


def _terminated(signum, frame):
    """SIGTERM / SIGHUP (a ``kill``, a closed terminal): unwind like an interrupt, so that what is
    running is stopped and cleaned up by its own ``finally`` — CalculiX, which runs in a session of
    its own, killed (``decks.ccx``), temporary folders removed — instead of the process vanishing
    and leaving them behind.  Exit code 128 + the signal's number, as the shell reports it."""
    raise SystemExit(128 + signum)


def main() -> None:
    """Console-script entry point: one clear line on stderr and exit 2 for bad input."""
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _terminated)
    try:
        _main()
    finally:
        # the process ends here: the collector's last passes over every object the imports
        # made (numba's, scipy's: ≈ 0.2 s of a simulation's run, eighteenth session) free
        # nothing the operating system does not free anyway — gc.freeze() leaves them to it.
        # Every file is written and closed before this (granular_cli.files writes each one
        # atomically; the materials database commits every statement).
        gc.freeze()


def _main() -> None:
    ex = _click_exceptions()
    try:
        rv = app(standalone_mode=False)
    except GranularError as exc:
        sys.stderr.write(f"error: {exc}\n")
        sys.exit(exc.exit_code)
    except ex.UsageError as exc:
        if type(exc).__name__ == "NoArgsIsHelpError" and exc.ctx is not None:
            sys.stdout.write(exc.ctx.get_help() + "\n")
            sys.exit(0)
        hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
        given = _given_value(exc)
        sys.stderr.write(f"error: {exc.format_message()}{given}{hint}\n")
        sys.exit(2)
    except typer.Abort:
        sys.stderr.write("aborted\n")
        sys.exit(1)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)
    except SystemError as exc:
        # Ctrl-C inside a compiled kernel: numba's dispatcher returns with the KeyboardInterrupt
        # set and Python raises SystemError from it — an interrupt, not a failure
        if not _interrupted(exc):
            raise
        sys.stderr.write("interrupted\n")
        sys.exit(130)
    sys.exit(rv if isinstance(rv, int) else 0)


def _interrupted(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt stands behind ``exc`` (its cause or context chain)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


if __name__ == "__main__":  # pragma: no cover
    main()
