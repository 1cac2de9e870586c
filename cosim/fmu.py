"""Thin layer over FMPy: extract and instantiate an FMU (FMI 2.0 or 3.0 co-simulation), route
its log messages, expose the raw fmi2/fmi3 calls; its interface is modeldesc.py's.

Nothing here knows about any particular model. The stepping loop calls the ctypes function
pointers returned by :meth:`Instance.raw` directly (no Python wrapper, no exception on status):
each returns the fmi2Status / fmi3Status as an int (the same numbers, 0 OK .. 4 Fatal).
"""

from __future__ import annotations

import atexit
import ctypes
import logging
import os
import shutil
from collections import deque

import fmpy
from fmpy import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave

from .fmi import (
    DISCARD,
    FLOAT_TYPES,  # noqa: F401 (plots.py takes it from here)
    WARNING,
)
from .modeldesc import (  # noqa: F401 (read_model_info and the rest: importable from here too)
    FmuReadError,
    ModelInfo,
    Variable,
    read_model_info,
    unsafe_entry,
)
from .owned_dirs import make_dir

log = logging.getLogger("cosim.fmu")


# ---------------------------------------------------------------------------------------------
# FMU log messages: one process-wide callback struct (FMPy's native proxy formats the varargs
# and forwards to a single Python function), routed to instances by instance name.

_LOG_ROUTES: dict[bytes, Instance] = {}
_LEAKED: list = []  # instances deliberately not freed (see Instance.safe_to_free)


def _logger(env, instance_name, status, category, message):
    inst = _LOG_ROUTES.get(instance_name)
    text = message.decode("utf-8", "replace") if message else ""
    if inst is not None:
        inst._on_log(status, category, text)
    else:
        log.warning("[%s] %s", instance_name, text)


_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_logger)
_CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
_CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
try:
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(_CALLBACKS))
except Exception as e:  # pragma: no cover - platform without the proxy library
    log.warning("FMPy logger proxy unavailable, FMU messages may be unformatted: %s", e)


# One extraction (so one copy of the shared library) per FMU file and process, shared by all
# instances and runs: FMUs are never unloaded anyway (see Instance.free), and some FMU runtimes
# (PythonFMU) run a buggy destructor per loaded copy at process exit.
_EXTRACTED: dict[tuple, str] = {}


def run_time_files(binary: str):
    """The zip entries an instance needs at run time: the model description, this platform's
    binaries folder (the library and any it loads beside it) and resources/ (FMI hands its
    location to the FMU); not sources/ nor documentation/, most of an FMU's files."""
    folder = binary.rsplit("/", 1)[0] + "/"
    return lambda name: (name == "modelDescription.xml" or name.startswith(folder)
                         or name.startswith("resources/"))


def extracted_dir(info: ModelInfo, shared: bool = True) -> str:
    """Extraction directory of an FMU file (its run-time files); shared=False gives a private
    copy (for FMUs that can be instantiated only once per process: a separate library copy per
    instance)."""
    path = info.path
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    if not shared:
        key = key + (len(_EXTRACTED),)
    d = _EXTRACTED.get(key)
    if d is None or not os.path.isdir(d):
        d = make_dir(path.stem)        # named by its owner: owned_dirs.py
        fmpy.extract(str(path), d, include=run_time_files(info.binary))
        _EXTRACTED[key] = d
    return d


def cleanup_extracted() -> None:
    """Remove the extraction directories (the loaded libraries stay mapped)."""
    for d in _EXTRACTED.values():
        shutil.rmtree(d, ignore_errors=True)
    _EXTRACTED.clear()


atexit.register(cleanup_extracted)


def fmu_libraries_loaded() -> list[str]:
    """Shared libraries mapped into this process from an FMU's binaries/<platform>/ folder
    (whoever loaded them: this master, fmpy.simulate_fmu, ...). Linux only (/proc)."""
    marker = f"/binaries/{fmpy.platform}/"
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as f:
            paths = {ln.split(None, 5)[-1].strip() for ln in f if marker in ln}
    except OSError:
        return []
    return sorted(p for p in paths if p.endswith(fmpy.sharedLibraryExtension) or
                  p.endswith(fmpy.sharedLibraryExtension + " (deleted)"))


def needs_hard_exit() -> bool:
    """True when FMU libraries with a known-bad exit-time destructor may be loaded (PythonFMU:
    finalizePythonInterpreter reads freed memory at exit and can abort the process)."""
    return bool(_LEAKED) or bool(fmu_libraries_loaded())


def hard_exit(code: int) -> None:
    """Flush, clean up and leave without running C-level exit handlers."""
    import sys

    cleanup_extracted()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # pragma: no cover
            pass
    os._exit(code)


class Instance:
    """One instantiated FMU: extraction dir, FMU2Slave or FMU3Slave, raw fmi2/fmi3 function
    pointers, its log."""

    LOG_KEEP = 50  # messages kept for error reports
    LOG_FORWARD = 100  # messages (warning and worse) forwarded to the Python log per instance

    def __init__(self, name: str, info: ModelInfo):
        self.name = name
        self.info = info
        self.messages: deque[tuple[int, str]] = deque(maxlen=self.LOG_KEEP)
        self.n_forwarded = 0
        self.n_warnings = 0
        once = bool(info.capabilities.get("canBeInstantiatedOnlyOncePerProcess"))
        self.unzipdir = extracted_dir(info, shared=not once)
        self.fmi = info.fmi
        self.prefix = f"fmi{self.fmi}"
        slave = FMU3Slave if self.fmi == 3 else FMU2Slave
        self.slave = slave(
            guid=info.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=info.model_identifier,
            instanceName=name,
        )
        self.component = None
        self.instantiated = False

    def fn(self, name: str) -> str:
        """The FMI function of this instance's version: fn("DoStep") -> "fmi3DoStep"."""
        return self.prefix + name

    # -- logging ------------------------------------------------------------------------------
    def _on_log(self, status: int, category, text: str) -> None:
        self.messages.append((status, text))
        if WARNING <= status <= DISCARD:   # Error and worse: shown once, in the failure's report
            self.n_warnings += 1
            if self.n_forwarded < self.LOG_FORWARD:
                self.n_forwarded += 1
                log.warning("[%s] %s", self.name, text)
                if self.n_forwarded == self.LOG_FORWARD:
                    log.warning("[%s] further FMU messages are not shown", self.name)
        else:
            log.debug("[%s] %s", self.name, text)

    def recent_messages(self, n: int = 10) -> list[str]:
        return [t for _, t in list(self.messages)[-n:]]

    def failure_messages(self, n: int = 10) -> list[str]:
        """The FMU's messages of status Discard or worse (else its last few messages)."""
        bad = [t for st, t in self.messages if st >= DISCARD]
        return bad[-n:] if bad else self.recent_messages(5)

    # -- lifecycle ----------------------------------------------------------------------------
    def instantiate(self) -> None:
        _LOG_ROUTES[self.name.encode("utf-8")] = self
        if self.fmi == 3:
            # FMI 3 messages come formatted, through a callback of this instance; the master
            # uses neither event mode nor early return (see docs/master.md, FMI 3.0)
            def on_log(env, status, category, message):
                self._on_log(status, category.decode("utf-8", "replace") if category else "",
                             message.decode("utf-8", "replace") if message else "")

            self.slave.instantiate(loggingOn=True, eventModeUsed=False,
                                   earlyReturnAllowed=False, logMessage=on_log)
        else:
            self.slave.instantiate(callbacks=_CALLBACKS, loggingOn=True)
        self.component = self.slave.component
        self.instantiated = True

    def raw(self, fname: str):
        """The ctypes function pointer of an fmi2/fmi3 function (returns the status as int)."""
        return self.slave._functions[fname]

    @property
    def safe_to_free(self) -> bool:
        """False for FMUs whose fmi2FreeInstance is known to break a Python host process:
        PythonFMU (0.7.0) FMUs corrupt the interpreter's heap on fmi2FreeInstance when the
        master itself runs in Python (crashes in the garbage collector later). Such instances
        are terminated but not freed; the memory goes back at process exit."""
        tool = (self.info.generation_tool or "").lower()
        return not tool.startswith("pythonfmu")

    def free(self, terminate: bool = True) -> None:
        """Terminate (if asked) and free the instance; never raises."""
        if self.instantiated:
            try:
                if terminate:
                    self.raw(self.fn("Terminate"))(self.component)
                if self.safe_to_free:
                    self.raw(self.fn("FreeInstance"))(self.component)
                else:
                    _LEAKED.append(self.slave)  # keep the library and instance referenced
            except Exception as e:  # pragma: no cover
                log.debug("freeing %s failed: %s", self.name, e)
            self.instantiated = False
        _LOG_ROUTES.pop(self.name.encode("utf-8"), None)
        # The shared library is deliberately not unloaded (no dlclose): FMUs that embed an
        # interpreter (pythonfmu) leave Python objects whose code lives in the library, and
        # the garbage collector crashes once it is unmapped.
