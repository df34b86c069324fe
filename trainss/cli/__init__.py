"""The ``trainss`` command line: parses, calls the library, prints.

Each module of this package defines ``COMMANDS``, a list of `Command`; they are
discovered automatically, so a new command is a new module.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
import warnings

from ..errors import InputError, RunError
from ._common import Command, UsageError, add_memory_argument, memory_limit_from_args

__all__ = ["main", "Command"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one clear line, exit status 2
        raise UsageError(f"{self.prog}: {message}")


def _commands() -> list[Command]:
    found = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        found += importlib.import_module(f"{__name__}.{info.name}").COMMANDS
    return found


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="trainss", description="Lateral dynamics of trains in confined flow.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in _commands():
        p = sub.add_parser(command.name, help=command.help, description=command.help)
        command.add_arguments(p)
        add_memory_argument(p)
        p.set_defaults(_run=command.run)
    return parser


def _note(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings of a run as one line each (``trainss: warning: ...``), without source lines."""
    print(f"trainss: warning: {_one_line(message)}", file=sys.stderr)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split("\n")).strip() or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status.

    Bad input (`trainss.InputError`, a usage error) prints one line and
    returns 2; a run that failed for another stated reason (`trainss.RunError`)
    prints one line and returns 1; any other exception is a bug and propagates
    with its traceback (exit status 1 from the console script).
    """
    try:
        args = build_parser().parse_args(argv)
        with memory_limit_from_args(args), warnings.catch_warnings():
            warnings.showwarning = _note
            return int(args._run(args) or 0)
    except UsageError as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except InputError as exc:
        print(f"trainss: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except RunError as exc:
        print(f"trainss: failed: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("trainss: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
