"""``motorlink`` itself: parse, run one command, print its text, turn errors into one line.

:func:`main` parses the arguments (:func:`motorlink.cli.parser.build_parser`), imports the
command's module from :mod:`motorlink.cli.commands` (named by ``args.handler``), calls its
function and prints the text it returns. A known failure (:class:`~motorlink.errors.MotorlinkError`,
or the builtin ``ValueError`` / ``OSError`` of a bad value or file) is one line
``motorlink CMD: error: ...`` and a hint, exit status 1; ``--debug`` shows the traceback instead.
Anything else is a bug in motorlink: one ``internal error`` line that says so, exit status 2.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import traceback
import warnings
from typing import Callable, Sequence

from .. import __version__
from ..errors import MotorlinkError
from .parser import build_parser

__all__ = ["main"]

#: Exit status of an error the user can fix (bad value, missing file, no convergence).
EXIT_ERROR = 1
#: Exit status of a bug in motorlink (an exception no command expects), as argparse's usage errors.
EXIT_BUG = 2


def _handler(spec: str) -> Callable[[argparse.Namespace], str]:
    """``"MODULE:FUNCTION"`` of :mod:`motorlink.cli.commands` -> the function (module imported now)."""
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(f"{__package__}.commands.{module}"), name)


def _user_message(exc: BaseException, args: argparse.Namespace) -> str:
    """The one-line message of an error; files named for decoding and OS errors."""
    if isinstance(exc, UnicodeDecodeError):
        name = next((getattr(args, a) for a in ("file", "source", "design") if getattr(args, a, None)), "the input")
        return (f"{name}: not UTF-8 text ({exc.reason}, byte 0x{exc.object[exc.start]:02x} at position {exc.start}); "
                "save it as UTF-8")
    if isinstance(exc, OSError) and exc.strerror:  # a raw OSError ("[Errno 13] ..."): file and reason
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror.lower()}"
    return str(exc).strip() or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``motorlink`` with ``argv``; return the exit status.

    0 ok; 1 an error with a one-line message (a bad value, a missing file, no convergence);
    2 a usage error (argparse) or a bug in motorlink; 130 interrupted.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        print(__version__)
        return 0
    if not getattr(args, "handler", None):
        parser.print_help()
        return 2

    def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"motorlink {args.command}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            if not args.debug:  # one line per warning, as errors; --debug keeps where it came from
                warnings.showwarning = _show_warning
            out = _handler(args.handler)(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (MotorlinkError, ValueError, OSError) as exc:  # one clear line and a hint, no traceback unless --debug
        if args.debug:
            traceback.print_exc()
            return EXIT_ERROR
        msg = _user_message(exc, args)
        print(f"motorlink {args.command}: error: {msg}", file=sys.stderr)
        if "hint:" not in msg:
            print(f"hint: see `motorlink {args.command} --help`", file=sys.stderr)
        return EXIT_ERROR
    except Exception as exc:  # noqa: BLE001 - the single top-level handler: any other exception is a bug
        # in motorlink, not a user error; say so in one line (the traceback with --debug), exit status 2.
        if args.debug:
            traceback.print_exc()
        else:
            print(f"motorlink {args.command}: internal error: {_user_message(exc, args)}", file=sys.stderr)
            print("hint: this is a bug in motorlink; run with --debug for the full traceback and report it",
                  file=sys.stderr)
        return EXIT_BUG
    if out:
        try:
            print(out)
        except BrokenPipeError:  # e.g. `motorlink modes ... | head`
            sys.stderr.close()
    return 0
