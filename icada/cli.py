"""The ``icada`` command line.

Each subcommand lives in its own module under :mod:`icada.commands` and exposes
``add_parser(subparsers) -> None`` and ``run(args) -> int``. User errors (:class:`IcadaError`) are
printed as one line on stderr with exit code 2; nothing else is printed for them.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from collections.abc import Sequence

from icada import __version__
from icada.errors import IcadaError

__all__ = ["main", "COMMANDS"]

#: Subcommand name -> module under icada.commands. Modules are imported lazily so that
#: ``icada inspect`` never pays for the solver or PyVista.
COMMANDS: dict[str, str] = {
    "inspect": "icada.commands.inspect",
    "convert": "icada.commands.convert",
    "simulate": "icada.commands.simulate",
    "plot": "icada.commands.plot",
    "export": "icada.commands.export",
    "bench": "icada.commands.bench",
    "sweep": "icada.commands.sweep",
}


def _available_commands() -> dict[str, str]:
    """Commands whose module exists in this installation."""
    found = {}
    for name, module in COMMANDS.items():
        if importlib.util.find_spec(module) is not None:
            found[name] = module
    return found


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's default prints usage too; keep one line
        sub = self.prog.removeprefix("icada").strip()
        raise IcadaError(f"{sub}: {message}" if sub else message)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand registered."""
    parser = _Parser(prog="icada", description="CAD B-splines to ANCF meshes and simulations.")
    parser.add_argument("--version", action="version", version=f"icada {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for module in _available_commands().values():
        importlib.import_module(module).add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit code (0 ok, 2 user error)."""
    try:
        args = build_parser().parse_args(argv)
        module = importlib.import_module(_available_commands()[args.command])
        return int(module.run(args) or 0)
    except IcadaError as exc:
        print(f"icada: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        # The solver's own errors (solver.errors.SolverError) are one-line user-facing messages too;
        # a numerical failure (DivergenceError) gets exit code 3, as `icada simulate` documents.
        from solver.errors import DivergenceError, SolverError

        if not isinstance(exc, SolverError):
            raise
        print(f"icada: error: {exc}", file=sys.stderr)
        return 3 if isinstance(exc, DivergenceError) else 2
    except BrokenPipeError:
        # stdout was closed by the reader (e.g. `icada inspect --json f | head`): not our error;
        # point stdout at devnull so the interpreter's final flush does not fail again
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("icada: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
