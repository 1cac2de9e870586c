"""Warm workers (Linux): the long-lived case workers forked from a fork server, so that a
worker's first case no longer pays the interpreter's start, the imports (cosim, numpy,
fmpy, the metrics function's modules), the JSON Schema's compilation and the reading of the
model descriptions, which the sweep process has done already in its checks.

The fork server is forked from the sweep process once per local sweep (start()), from the
spawner thread of cosim.sweep.workers; from then on it is one thread, so the workers it forks
are forked from a one-thread process. It closes every file it inherited (the sweep's
outputs, its lock, other workers' pipes), drops the sweep's extraction directories and
signal handlers, and answers requests on a Unix socket: "fork" (a worker with fresh stdin,
stdout and stderr pipes, whose sweep-side ends travel back over the socket, SCM_RIGHTS) and
"wait PID 0|1" (the worker's exit code, blocking or not; the server is its parent). A worker
is a ForkedProc to cosim.sweep.workers, the same as a Popen: the same line protocol
(case.serve), the same crash records (the exit code, its stderr's tail), killed by pid. Each
dies with its server (PR_SET_PDEATHSIG), the server with the sweep's spawner thread; both
leave with os._exit (the sweep's exit handlers are not theirs).
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import sys
import threading
import time

PR_SET_PDEATHSIG = 1
MAX_FD = 1 << 16


def available() -> bool:
    return sys.platform.startswith("linux") and hasattr(socket, "send_fds")


def _die_with(parent: int) -> None:
    """SIGKILL this process when its parent ends (Linux); a parent already gone ends it."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:
        os._exit(1)


def _as_child(keep: list[int]) -> None:
    """A forked process's first steps: default signal handling (Ctrl-C as in a fresh
    interpreter) and no inherited file but `keep`: a worker's three pipes become its 0, 1,
    2; the server keeps its one socket, with /dev/null as 0, 1, 2."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if len(keep) == 3:
        for fd, target in zip(keep, (0, 1, 2), strict=True):
            os.dup2(fd, target)
        os.closerange(3, MAX_FD)
        return
    (sock,) = keep
    null = os.open(os.devnull, os.O_RDWR)
    for target in (0, 1, 2):
        os.dup2(null, target)
    os.closerange(3, sock)
    os.closerange(sock + 1, MAX_FD)
    _fresh_streams()


def _fresh_streams() -> None:
    """sys.stdin/stdout/stderr anew over fds 0, 1, 2 (the inherited objects may hold
    another thread's lock or buffered bytes of the sweep's)."""
    sys.stdin = open(0, encoding="utf-8", closefd=False)
    sys.stdout = open(1, "w", encoding="utf-8", closefd=False)
    sys.stderr = open(2, "w", encoding="utf-8", closefd=False)


def _serve_worker() -> None:
    """A forked worker: case.serve() on its own stdin/stdout/stderr, then leave (its own
    extraction directories removed, none of the sweep's exit handlers run)."""
    import traceback

    from .. import fmu
    from .case import serve

    _fresh_streams()
    for name in ("", "cosim"):      # logging as a fresh interpreter has it: no handlers
        logger = logging.getLogger(name or None)
        logger.handlers.clear()
        logger.setLevel(logging.WARNING if not name else logging.NOTSET)
    code = 0
    try:
        serve()
    except BaseException:  # noqa: BLE001 - told on stderr, as an interpreter would
        traceback.print_exc()
        code = 1
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except OSError:
            pass
    fmu.cleanup_extracted()
    os._exit(code)


def _server(sock: socket.socket, parent: int) -> None:
    """The fork server's loop (never returns)."""
    _die_with(parent)
    from .. import fmu

    fmu._EXTRACTED.clear()              # the sweep's: never removed from here
    me = os.getpid()
    f = sock.makefile("r", encoding="utf-8")
    for line in f:
        word, *args = line.split()
        if word == "fork":
            ends = [os.pipe() for _ in range(3)]          # stdin, stdout, stderr
            pid = os.fork()
            if pid == 0:
                sock.close()
                _die_with(me)
                _as_child([ends[0][0], ends[1][1], ends[2][1]])
                _serve_worker()
            for fd in (ends[0][0], ends[1][1], ends[2][1]):
                os.close(fd)
            theirs = [ends[0][1], ends[1][0], ends[2][0]]
            socket.send_fds(sock, [f"{pid}\n".encode()], theirs)
            for fd in theirs:
                os.close(fd)
        elif word == "wait":
            pid, block = int(args[0]), args[1] == "1"
            try:
                got, status = os.waitpid(pid, 0 if block else os.WNOHANG)
                reply = "none" if got == 0 else str(os.waitstatus_to_exitcode(status))
            except ChildProcessError:
                reply = "gone"
            sock.sendall(f"{reply}\n".encode())
    os._exit(0)


class ForkServer:
    """The sweep side of a fork server."""

    def __init__(self):
        for stream in (sys.stdout, sys.stderr):      # nothing buffered is forked along
            stream.flush()
        mine, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:                                   # the server
            try:
                mine.close()
                _as_child([theirs.fileno()])
                _server(theirs, parent)
            finally:
                os._exit(1)
        theirs.close()
        self.pid, self.sock = pid, mine
        self.lock = threading.Lock()

    def _reply(self) -> str:
        """One reply line (requests and replies alternate, under self.lock)."""
        data = b""
        while not data.endswith(b"\n"):
            got = self.sock.recv(64)
            if not got:
                break
            data += got
        return data.decode().strip()

    def fork(self) -> ForkedProc:
        with self.lock:
            self.sock.sendall(b"fork\n")
            msg, fds, _, _ = socket.recv_fds(self.sock, 64, 3)
        if len(fds) != 3:
            raise OSError("the fork server did not fork a worker")
        return ForkedProc(self, int(msg.decode().strip()), fds)

    def wait(self, pid: int, block: bool) -> int | None:
        """The worker's exit code; None while it runs, or when it cannot be known (the
        server gone: its workers with it)."""
        try:
            with self.lock:
                self.sock.sendall(f"wait {pid} {int(block)}\n".encode())
                reply = self._reply()
        except OSError:
            return None
        return int(reply) if reply.lstrip("-").isdigit() else None

    def close(self) -> None:
        """End the server (its workers, idle or not, end with it)."""
        try:
            self.sock.close()
        finally:
            os.waitpid(self.pid, 0)


class ForkedProc:
    """A forked worker, as cosim.sweep.workers uses a subprocess.Popen."""

    def __init__(self, server: ForkServer, pid: int, fds: list[int]):
        self.server, self.pid, self.returncode = server, pid, None
        self.stdin = open(fds[0], "w", encoding="utf-8")
        self.stdout = open(fds[1], encoding="utf-8")
        self.stderr = open(fds[2], encoding="utf-8")

    def poll(self) -> int | None:
        if self.returncode is None:
            self.returncode = self.server.wait(self.pid, False)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        import subprocess

        if timeout is None:
            if self.returncode is None:
                self.returncode = self.server.wait(self.pid, True)
            return self.returncode
        end = time.monotonic() + timeout
        while self.poll() is None:
            if time.monotonic() > end:
                raise subprocess.TimeoutExpired(f"worker {self.pid}", timeout)
            time.sleep(0.01)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


__all__ = ["available", "ForkServer", "ForkedProc"]
