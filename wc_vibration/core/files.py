"""File modes: a file written through a temporary file gets the mode a plain ``open`` would give it.

``tempfile.mkstemp`` and ``NamedTemporaryFile`` create files readable by their owner only (0600), so a page or a
library renamed or linked into place from one would stay unreadable to a clinician's account or a web server,
unlike every other file the package writes, which follows the umask.
"""

from __future__ import annotations

import os


def umask() -> int:
    """The process's file-mode creation mask (read by setting it and setting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def follow_umask(fd: int) -> None:
    """Give the open file ``fd`` the mode ``open`` would have made: ``0666 & ~umask`` (0644 under umask 022)."""
    os.fchmod(fd, 0o666 & ~umask())
