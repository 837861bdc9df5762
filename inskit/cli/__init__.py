"""The ``inskit`` console script: parse, call one library function, print or write.

One module per command (:mod:`.characterize`, :mod:`.record`, ...), each with ``register(sub)``
that adds its parser and sets ``func``; this module only dispatches and maps errors to exit codes.

Exit codes: 0 success, 2 bad usage or bad input (one clear line on stderr), 1 internal fault,
3 a failing verdict (``inskit validate``).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

from .. import __version__
from ..errors import InskitError
from ._common import EXIT_FAULT, EXIT_INPUT, EXIT_OK, Parser

__all__ = ["build_parser", "main"]

#: the command modules, in the order ``inskit --help`` lists them
COMMANDS = ("characterize", "record", "export", "simulate", "validate")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="inskit", description="From a raw MEMS IMU log to a Kalman-filter error model.")
    p.add_argument("--version", action="version", version=f"inskit {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        # `inskit` or `inskit record` alone: show what there is to do
        if args.command == "record":
            parser.parse_args(["record", "--help"])
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    logging.basicConfig(level=logging.WARNING, format="inskit: %(levelname)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except InskitError as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"inskit: error: {msg}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("inskit: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # an internal fault: one line unless asked for the traceback
        if os.environ.get("INSKIT_DEBUG"):
            raise
        print(f"inskit: internal error: {type(exc).__name__}: {exc} "
              "(please report it; set INSKIT_DEBUG=1 for the traceback)", file=sys.stderr)
        return EXIT_FAULT
