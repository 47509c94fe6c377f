"""The ``wc-vibration`` command line: a thin front over the numerical core, one module per command family
(:mod:`.model`, :mod:`.rides`, :mod:`.exposure`, :mod:`.calibrate`, :mod:`.report`, :mod:`.study`, :mod:`.replay`) over shared helpers
(:mod:`.common`, and :mod:`.sources` for the record source options every offline command takes).

Every error a user can cause ends in one readable line on stderr and exit code 2; Ctrl-C at any moment, one
line and exit 130. Start-up imports only what argparse needs (numpy, PyYAML): every command imports its own
libraries when it runs (``make bench``: bench_startup.py).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence
from typing import NoReturn

from ..core.errors import WcVibrationError
from ..exits import EXIT_INTERRUPTED, EXIT_USAGE, Parser, interrupted_line
from . import calibrate, exposure, model, replay, report, rides, sources, study
from .common import PROG

FAMILIES = (model, rides, exposure, calibrate, report, study, replay)


def build_parser() -> Parser:
    """The argument parser with every sub-command."""
    parser = Parser(prog=PROG, description="8-DOF occupant-wheelchair vibration model (wc_vibration).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for family in FAMILIES:
        family.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code.

    Ctrl-C raises KeyboardInterrupt from here on, so that what a command writes under a temporary name is
    removed on the way out (``core.files.atomic_path``) before the one line is printed.
    """
    signal.signal(signal.SIGINT, signal.default_int_handler)
    previous_hook, sys.unraisablehook = sys.unraisablehook, _unraisable
    _COMMAND.update(running=True, swallowed=False, run=_COMMAND["run"] + 1)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)  # the command line as given (report shows it)
        if getattr(args, "command", None) == "transmissibility" and args.cushion is None:
            if args.damping is None and args.stiffness is None and args.mass is None:
                args.cushion = "all"
        code = int(args.func(args))
        if _COMMAND["swallowed"]:  # a Ctrl-C Python could not raise came while the command finished
            raise KeyboardInterrupt
    except WcVibrationError as err:
        sources.flush(False)  # a failed command says one line
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        sources.flush(False)
        sys.stderr.write(interrupted_line(PROG))
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        raise  # console_main exits quietly
    except Exception as err:
        if _interrupted(err):
            # Ctrl-C inside a C extension's initialisation (scipy's, while a command imports it) or a class's
            # __set_name__ surfaces as an ImportError or RuntimeError caused by the KeyboardInterrupt: still an
            # interrupt, one line
            sources.flush(False)
            sys.stderr.write(interrupted_line(PROG))
            return EXIT_INTERRUPTED
        if not isinstance(err, OSError):
            raise
        sources.flush(False)
        print(f"{PROG}: error: {err.strerror or err}: {err.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_USAGE
    finally:
        sys.unraisablehook = previous_hook
        _COMMAND["running"] = False
    sources.flush()
    return code


#: Whether a command is running in :func:`main`, and whether a Ctrl-C was swallowed meanwhile (:func:`_unraisable`).
_COMMAND = {"running": False, "swallowed": False, "run": 0}


def _unraisable(unraisable) -> None:
    """A Ctrl-C that lands in a callback Python cannot raise from (a weakref's, a __del__) would be printed as
    'Exception ignored' and the command would run on: raise SIGINT again, so that it arrives in the command's
    own code as the KeyboardInterrupt :func:`main` turns into one line (and should the command finish first, it
    still ends as interrupted). Anything else as Python reports it."""
    if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
        import os
        import threading
        import time

        _COMMAND["swallowed"] = True  # main ends the command as interrupted even if it finishes first
        main_id = threading.main_thread().ident
        run = _COMMAND["run"]  # this command's: a later one (main called again in this process) is not signalled

        def in_hook() -> bool:  # whether the main thread is still in this hook (starting this thread included)
            frame = sys._current_frames().get(main_id)
            while frame is not None:
                if frame.f_code is _unraisable.__code__:
                    return True
                frame = frame.f_back
            return False

        def again() -> None:  # not while the hook runs: Python would run the handler in it and ignore it again
            while _COMMAND["running"] and _COMMAND["run"] == run and in_hook():
                time.sleep(0.001)
            if _COMMAND["running"] and _COMMAND["run"] == run:
                os.kill(os.getpid(), signal.SIGINT)

        threading.Thread(target=again, daemon=True).start()
        return
    sys.__unraisablehook__(unraisable)


def _interrupted(err: BaseException) -> bool:
    """Whether ``err`` was caused by a KeyboardInterrupt (somewhere along its causes or contexts)."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return False


def console_main() -> NoReturn:
    """Run ``wc-vibration`` (the console script enters through :func:`wc_vibration.console.wc_vibration`).

    A reader that stops early (``wc-vibration ... | head``) closes the pipe: exit quietly, as Unix tools do
    (status 141 = 128 + SIGPIPE), instead of printing "Broken pipe".
    """
    try:
        code = main()
        sys.stdout.flush()
    except BrokenPipeError:
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        sys.exit(141)
    sys.exit(code)


if __name__ == "__main__":
    console_main()
