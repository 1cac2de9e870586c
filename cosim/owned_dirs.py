"""Temporary folders that name their owning process, so that what a killed process left (a
SIGKILL, a crash, a timeout: no exit handler ran) is removed by the next cosim process that
makes one: FMU extractions (fmu.py), unpacked SSP packages (ssp/read.py).

A folder is <tmp>/cosim-<label>-p<pid>-s<start>-n<ns>-<8 random>: the process id, its start
time (clock ticks since boot, field 22 of /proc/<pid>/stat) and its pid namespace (the inode
of /proc/self/ns/pid); start and ns are 0 where there is no /proc. A folder of another
process is stale when
- on Linux, in this pid namespace: that pid is gone, a zombie, or another process (another
  start time: the pid was reused);
- otherwise (no /proc, or another namespace sharing the folder): it is older than a day (and,
  on POSIX without /proc, its pid is gone).
Folders of the older naming, which named no owner (cosim-<label>-<8 random>, cosim_ssp_<8
random>), are stale when older than a day and hold an FMU's or an SSP package's files. Nothing
else is touched: no other names, no other user's folders, never this process's own.
The scan is one listing of the temporary folder, once per process (a forked child is another
process: it scans once too)."""

from __future__ import annotations

import os
import re
import shutil
import stat
import sys
import tempfile
import time

DAY_S = 86400.0
OWNED_RE = re.compile(r"^cosim-.+-p(\d+)-s(\d+)-n(\d+)-[a-z0-9_]{8}$")
LEGACY_RE = re.compile(r"^(?:cosim-.+-|cosim_ssp_)[a-z0-9_]{8}$")
LEGACY_MARKS = ("modelDescription.xml", "SystemStructure.ssd")   # an FMU's, an SSP's
HAS_PROC = sys.platform.startswith("linux") and os.path.isdir("/proc/self")

_OWN: tuple[int, str, str] | None = None     # (pid, start, ns) of this process
_SCANNED_IN: int | None = None               # the pid that has scanned


def _stat_start(pid: int) -> str | None:
    """The start time of a running process from /proc/<pid>/stat; None when gone or a
    zombie (comm, field 2, may hold spaces and parentheses: split after the last ')')."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            data = f.read()
    except OSError:
        return None
    fields = data[data.rindex(b")") + 2:].split()
    if fields[0] in (b"Z", b"X"):
        return None
    return fields[19].decode()


def _namespace() -> str:
    try:
        return str(os.stat("/proc/self/ns/pid").st_ino)
    except OSError:
        return "0"


def owner_token() -> tuple[int, str, str]:
    """(pid, start, ns) of this process, read anew after a fork."""
    global _OWN
    pid = os.getpid()
    if _OWN is None or _OWN[0] != pid:
        start = _stat_start(pid) if HAS_PROC else None
        _OWN = (pid, start or "0", _namespace() if HAS_PROC else "0")
    return _OWN


def make_dir(label: str) -> str:
    """A new folder of this process (after removing the stale ones, once per process)."""
    global _SCANNED_IN
    pid, start, ns = owner_token()
    if _SCANNED_IN != pid:
        _SCANNED_IN = pid
        remove_stale()
    return tempfile.mkdtemp(prefix=f"cosim-{label}-p{pid}-s{start}-n{ns}-")


def _pid_gone(pid: int) -> bool:
    if os.name != "posix":
        return True             # no safe probe (os.kill would end it): the age alone decides
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:
        return False            # another user's process
    return False


def _is_stale(name: str, path: str, now: float, st) -> bool:
    old = now - st.st_mtime > DAY_S
    m = OWNED_RE.match(name)
    if m is None:
        return old and any(os.path.isfile(os.path.join(path, f)) for f in LEGACY_MARKS)
    pid, start, ns = int(m.group(1)), m.group(2), m.group(3)
    me = owner_token()
    if (pid, start, ns) == me:
        return False
    if HAS_PROC and ns == me[2]:
        return _stat_start(pid) != start
    return old and (HAS_PROC or _pid_gone(pid))


def stale_folders(folder: str | None = None, now: float | None = None) -> list[str]:
    """The stale cosim folders in `folder` (default: the temporary folder), by path."""
    folder = folder or tempfile.gettempdir()
    now = time.time() if now is None else now
    uid = os.getuid() if hasattr(os, "getuid") else None
    found = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return found
    for e in entries:
        if not (e.name.startswith("cosim") and LEGACY_RE.match(e.name)):
            continue            # LEGACY_RE matches the owned names too
        try:
            st = e.stat(follow_symlinks=False)
        except OSError:
            continue
        if not stat.S_ISDIR(st.st_mode) or (uid is not None and st.st_uid != uid):
            continue
        if _is_stale(e.name, e.path, now, st):
            found.append(e.path)
    return found


def remove_stale(folder: str | None = None) -> int:
    """Remove the stale cosim folders (another process may be removing them too)."""
    gone = stale_folders(folder)
    for path in gone:
        shutil.rmtree(path, ignore_errors=True)
    return len(gone)
