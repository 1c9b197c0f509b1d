"""The ``railti`` command.

Each sub-command lives in its own module under :mod:`railti.commands` and exposes
``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``. Those modules import
nothing heavy at module level (no NumPy, SciPy, Taichi, Rerun), so ``railti --help`` is instant;
the work happens inside ``run``.

Errors meant for the user (:class:`railti.errors.InputError`, :class:`SolverError`) are printed
as one line on stderr with exit status 2 (bad input) or 3 (solver failure); never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from railti import __version__

# name -> module under railti.commands; order is the order of `railti --help`.
COMMANDS = {
    "contact": "railti.commands.contact",
    "conicity": "railti.commands.conicity",
    "demo": "railti.commands.demo",
    "receptance": "railti.commands.receptance",
    "run": "railti.commands.run",
    "vehicle": "railti.commands.vehicle",
    "wheelset": "railti.commands.wheelset",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railti",
        description="Railway vehicle on flexible track with exact wheel-rail rolling contact.",
    )
    parser.add_argument("--version", action="version", version=f"railti {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=module.HELP, description=module.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    from railti.errors import InputError, SolverError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args._module.run(args) or 0)
    except InputError as exc:
        print(f"railti {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SolverError as exc:
        print(f"railti {args.command}: solver failed: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print(f"railti {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:          # `railti ... --json | head`: the reader left, not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())   # no second error at exit
        return 141                   # 128 + SIGPIPE, as a shell reports it


if __name__ == "__main__":
    sys.exit(main())
