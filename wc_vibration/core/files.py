"""Writing files whole or not at all, with the mode a plain ``open`` would give them: the one home of the
package's atomic writes (a bag, a table, a figure, a page, a library).

:func:`atomic_path` writes a new output (a bag directory or a file) that must not exist; :func:`atomic_file`
replaces a file. Either moves a hidden sibling onto the target when the block completes, so Ctrl-C or an error
leaves the old file or nothing, never half of one.


``tempfile.mkstemp`` and ``NamedTemporaryFile`` create files readable by their owner only (0600), so a page or a
library renamed or linked into place from one would stay unreadable to a clinician's account or a web server,
unlike every other file the package writes, which follows the umask.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import OutputError


def umask() -> int:
    """The process's file-mode creation mask (read by setting it and setting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def follow_umask(fd: int) -> None:
    """Give the open file ``fd`` the mode ``open`` would have made: ``0666 & ~umask`` (0644 under umask 022)."""
    os.fchmod(fd, 0o666 & ~umask())


def output_folder(target: Path) -> None:
    """Make the folder ``target`` goes into, with its parents, as ``ros2 bag record -o a/b`` does; OutputError
    naming the folder if it cannot be made (a file in the way, no permission)."""
    folder = target.parent
    if folder.is_dir():
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{folder}: cannot make the output's folder ({err.strerror or err})") from None


@contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """A hidden sibling path to write to; moved onto ``target`` only if the block completes. The target's folder
    is made if it does not exist.

    Raises
    ------
    OutputError
        If ``target`` exists already (nothing is overwritten) or its folder cannot be made.
    """
    target = Path(target)
    if target.exists():
        raise OutputError(f"{target}: exists already; remove it or choose another output path")
    output_folder(target)
    # A hidden folder beside the target holds the partial output under the target's own name, so the
    # storage file inside a bag directory is named as rosbag2 names it (<bag>/<bag>_0.mcap or similar).
    scratch = target.parent / f".{target.name}.partial-{os.getpid()}"
    shutil.rmtree(scratch, ignore_errors=True)
    try:  # a Ctrl-C from here on, even while the folder is being made, removes it on the way out
        scratch.mkdir()
        yield scratch / target.name
        os.replace(scratch / target.name, target)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


@contextmanager
def atomic_file(target: str | Path) -> Iterator[Path]:
    """The path to write ``target`` through: a hidden sibling renamed onto it when the block completes (an
    existing file is replaced; an interrupted or failed write leaves the old file or nothing).

    A target that is a link or not a regular file (``/dev/stdout``, a pipe) is written directly: renaming onto
    it would replace the link, not write through it. The target's folder is made if it does not exist
    (OutputError if it cannot be).
    """
    target = Path(target)
    if target.is_symlink() or (target.exists() and not target.is_file()):
        yield target
        return
    output_folder(target)
    partial = target.parent / f".{target.name}.partial-{os.getpid()}{target.suffix}"
    try:
        yield partial
        os.replace(partial, target)
    finally:
        partial.unlink(missing_ok=True)
