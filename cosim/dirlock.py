"""One run owns its output directory for its whole life: OUTDIR/.cosim.lock, held with
flock() and holding the owner's pid.

The kernel drops the flock when its process ends, however it ends (SIGKILL included), so a
lock file left behind by a dead run is recognised by nobody holding it and taken over with a
note; a second live run is refused (BadInput, exit 2) with the directory and the owner's pid.
The file is unlinked when released; a run that opened it just before the unlink sees that its
inode is no longer the one at the path and tries again.
"""

from __future__ import annotations

import fcntl
import logging
import os
from pathlib import Path

from .errors import BadInput, Issue

log = logging.getLogger("cosim")

LOCK_FILE = ".cosim.lock"


def _owner(fd: int) -> str:
    os.lseek(fd, 0, os.SEEK_SET)
    text = os.read(fd, 200).decode("ascii", "replace").strip()
    return text.split()[0] if text else ""


class DirLock:
    """The held lock of one directory; release() once (also fine after a fork's exit)."""

    def __init__(self, path: Path, fd: int):
        self.path, self.fd = path, fd

    def release(self) -> None:
        if self.fd < 0:
            return
        try:
            self.path.unlink(missing_ok=True)   # while still held: nobody else has it
        finally:
            os.close(self.fd)
            self.fd = -1


def lock_dir(folder: Path, option: str = "-o/--outdir") -> DirLock:
    """Take the lock of `folder` (which exists) or raise BadInput naming the owner."""
    path = folder / LOCK_FILE
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise BadInput(Issue(f"cannot create the lock file {LOCK_FILE}: "
                                 f"{e.strerror or e}", file=str(folder), json_path=option)) \
                from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = _owner(fd)
            os.close(fd)
            raise BadInput(Issue(
                f"the output directory is in use by another cosim run (pid {owner or '?'}); "
                "wait for it to end or give another output directory", file=str(folder),
                json_path=option)) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if not same:                 # released and unlinked between our open and flock
            os.close(fd)
            continue
        stale = _owner(fd)
        if stale:
            log.warning("%s: taking over the lock of pid %s, which ended without releasing "
                        "it", folder, stale)
        lock = DirLock(path, fd)
        try:
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError as e:
            lock.release()
            raise BadInput(Issue(f"cannot write the lock file {LOCK_FILE}: "
                                 f"{e.strerror or e}", file=str(folder), json_path=option)) \
                from None
        return lock


__all__ = ["LOCK_FILE", "DirLock", "lock_dir"]
