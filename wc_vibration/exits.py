"""Exit codes, the one-line error and interrupted messages, and the parser that exits with one line: shared by
the command line, the console scripts and the nodes. A leaf: it imports nothing of the package."""

from __future__ import annotations

import argparse
from typing import NoReturn

#: A bad input or a refused request: one readable line on stderr.
EXIT_USAGE = 2
#: 128 + SIGINT, as a shell reports a command ended by Ctrl-C.
EXIT_INTERRUPTED = 130


def error_line(prog: str, message: object) -> str:
    """The one line a command prints for an error it refuses."""
    return f"{prog}: error: {message}\n"


def interrupted_line(prog: str) -> str:
    """The one line a command interrupted by Ctrl-C prints."""
    return f"{prog}: interrupted (nothing half-written is left behind)\n"


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), exit :data:`EXIT_USAGE`."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, error_line(self.prog, message))
