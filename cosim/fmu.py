"""Thin layer over FMPy: read an FMU's interface (FMI 2.0 or 3.0 co-simulation), instantiate
it, expose the raw fmi2/fmi3 calls.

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
import tempfile
import zipfile
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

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

from .enums import items_of
from .fmi import (  # FLOAT_TYPES, KIND_CTYPE, type_label: checks.py and plots.py take them here
    DISCARD,
    FLOAT_TYPES,  # noqa: F401
    KIND_CTYPE,  # noqa: F401
    KIND_OF_TYPE,
    KIND_OF_TYPE3,
    WARNING,
    type_label,  # noqa: F401
)

log = logging.getLogger("cosim.fmu")

class FmuReadError(Exception):
    """The FMU file is missing, unreadable or not usable by this master."""


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str  # FMI 2: Real, Integer, Boolean, String, Enumeration; FMI 3: Float64, Int32, ...
    causality: str  # parameter, calculatedParameter, input, output, local, independent,
    #                 structuralParameter (FMI 3)
    variability: str  # constant, fixed, tunable, discrete, continuous
    initial: str | None
    unit: str | None  # from the variable or its declaredType; None when absent
    start: str | None
    description: str | None = None
    declared_type: str | None = None
    fmi: int = 2           # the FMI major version of the FMU that declares it
    shape: tuple = ()      # FMI 3 array dimensions (arrays are not supported by the master)
    items: tuple = ()      # an Enumeration's (name, value) items (cosim/enums.py)

    @property
    def kind(self) -> str | None:
        """The value store a connection or recording of this variable uses; None for types
        the loop does not move (String, Binary, Clock, arrays)."""
        if self.shape:
            return None
        return (KIND_OF_TYPE3 if self.fmi == 3 else KIND_OF_TYPE).get(self.type)


@dataclass
class ModelInfo:
    """The parts of an FMU's modelDescription.xml the master needs."""

    path: Path
    guid: str
    model_name: str
    model_identifier: str
    fmi_version: str
    generation_tool: str | None
    default_experiment: dict
    variables: dict[str, Variable] = field(default_factory=dict)
    capabilities: dict = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)  # FMPy validation findings
    binary: str = ""   # the shared library for this platform, inside the zip
    # output -> the variables it depends on directly at a communication point (ModelStructure
    # Outputs); None where undeclared, which FMI reads as every input
    dependencies: dict[str, tuple[str, ...] | None] = field(default_factory=dict)
    kinds: tuple[str, ...] = ("CoSimulation",)   # the interfaces it offers (cosim runs CS)

    @property
    def fmi(self) -> int:
        """The FMI major version: 2 or 3."""
        return 3 if self.fmi_version.startswith("3.") else 2

    def by_causality(self, *causalities: str) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality in causalities]


def _unit_of(v) -> str | None:
    unit = v.unit
    if not unit and v.declaredType is not None:
        unit = getattr(v.declaredType, "unit", None)
    return unit or None


def unsafe_entry(name: str) -> bool:
    """A zip entry that would land outside the folder it is extracted to (an absolute path,
    a drive, '..' climbing out)."""
    norm = name.replace("\\", "/")
    if norm.startswith("/") or (len(norm) > 1 and norm[1] == ":"):
        return True
    depth = 0
    for part in norm.split("/"):
        depth += -1 if part == ".." else (part not in ("", "."))
        if depth < 0:
            return True
    return False


def read_model_info(path: str | os.PathLike, cosimulation: bool = True) -> ModelInfo:
    """Read an FMU's interface; raise FmuReadError with a readable message on any problem.
    cosimulation=False (cosim info) also reads a Model Exchange-only FMU."""
    path = Path(path)
    try:
        os.stat(path)
    except FileNotFoundError:
        raise FmuReadError(f"FMU file not found: {path}") from None
    except OSError as e:            # a name too long, a loop of links, a folder not readable
        raise FmuReadError(f"cannot read the FMU file: {e.strerror or e}: {path}") from None
    if path.is_dir():
        raise FmuReadError(f"FMU path is a directory, not an .fmu file: {path}")
    if not os.access(path, os.R_OK):
        raise FmuReadError(f"FMU file is not readable: {path}")
    if not zipfile.is_zipfile(path):
        raise FmuReadError(f"not an FMU (not a zip archive): {path}")
    try:
        with zipfile.ZipFile(path) as z:
            listed = z.namelist()
    except (OSError, zipfile.BadZipFile) as e:
        raise FmuReadError(f"cannot open FMU {path}: {e}") from e
    for name in listed:             # extraction must stay inside the extraction folder
        if unsafe_entry(name):
            raise FmuReadError(f"unsafe path in the FMU (outside its folder): {name!r} "
                               f"in {path}")
    names = set(listed)
    if "modelDescription.xml" not in names:
        raise FmuReadError(f"not an FMU (no modelDescription.xml): {path}")
    problems: list[str] = []
    try:
        md = fmpy.read_model_description(str(path), validate=True)
    except Exception as e:  # fmpy raises plain Exceptions with the validation text
        # FMPy's validation findings (e.g. an Integer declared "continuous", a unit missing
        # from UnitDefinitions) do not stop this master; they are reported as warnings.
        try:
            md = fmpy.read_model_description(str(path), validate=False)
        except Exception as e2:
            raise FmuReadError(f"invalid modelDescription.xml in {path}: {e2}") from e2
        problems = [ln.strip("- ").strip() for ln in str(e).splitlines()[1:] if ln.strip()]
        problems = problems or [str(e)]
    if md.fmiVersion not in ("2.0", "3.0"):
        raise FmuReadError(f"FMI version {md.fmiVersion} not supported (need 2.0 or 3.0): "
                           f"{path}")
    kinds = tuple(k for k, el in (("CoSimulation", md.coSimulation),
                                  ("ModelExchange", md.modelExchange)) if el is not None)
    if md.coSimulation is None and (cosimulation or md.modelExchange is None):
        if md.modelExchange is not None:
            raise FmuReadError(f"{path.name} is a Model Exchange FMU (no <CoSimulation>): "
                               "cosim is a co-simulation master and runs co-simulation FMUs "
                               "only; integrate it with a Model Exchange host (e.g. "
                               f"fmpy.simulate_fmu(..., fmi_type='ModelExchange')): {path}")
        raise FmuReadError(f"FMU does not support co-simulation: {path}")
    fmi = 3 if md.fmiVersion == "3.0" else 2
    cs = md.coSimulation or md.modelExchange   # info of a Model Exchange-only FMU
    ident = cs.modelIdentifier
    plat = fmpy.platform_tuple if fmi == 3 else fmpy.platform
    binary = f"binaries/{plat}/{ident}{fmpy.sharedLibraryExtension}"
    if binary not in names:
        have = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and
                       n.count("/") >= 2 and n.split("/")[1]})
        raise FmuReadError(
            f"FMU has no binary for this platform ({binary} missing; platforms present: "
            f"{', '.join(have) or 'none'}): {path}"
        )
    de = md.defaultExperiment
    info = ModelInfo(
        path=path,
        guid=md.guid,
        model_name=md.modelName,
        model_identifier=ident,
        fmi_version=md.fmiVersion,
        generation_tool=md.generationTool,
        default_experiment={
            k: getattr(de, k) for k in ("startTime", "stopTime", "stepSize", "tolerance")
        } if de is not None else {},
        capabilities={
            "canHandleVariableCommunicationStepSize":
                md.coSimulation.canHandleVariableCommunicationStepSize,
            "canGetAndSetFMUstate": md.coSimulation.canGetAndSetFMUstate,
            "canBeInstantiatedOnlyOncePerProcess":
                md.coSimulation.canBeInstantiatedOnlyOncePerProcess,
            **({"hasEventMode": md.coSimulation.hasEventMode,
                "mightReturnEarlyFromDoStep": md.coSimulation.mightReturnEarlyFromDoStep}
               if fmi == 3 else {}),
        } if md.coSimulation is not None else {},
        kinds=kinds,
        problems=problems,
        binary=binary,
    )
    for v in md.modelVariables:
        if v.name in info.variables:
            raise FmuReadError(f"two variables named {v.name!r} in {path.name} (value "
                               f"references {info.variables[v.name].vr} and "
                               f"{v.valueReference}): {path}")
        info.variables[v.name] = Variable(
            name=v.name,
            vr=int(v.valueReference),
            type=v.type,
            causality=v.causality or "local",
            variability=v.variability or "continuous",
            initial=v.initial,
            unit=_unit_of(v),
            start=v.start,
            description=v.description,
            declared_type=v.declaredType.name if v.declaredType is not None else None,
            fmi=fmi,
            shape=tuple(d.start if d.start is not None else
                        (d.variable.name if d.variable is not None else "?")
                        for d in v.dimensions) if fmi == 3 else (),
            items=items_of(v),
        )
    for u in md.outputs:
        info.dependencies[u.variable.name] = (
            None if u.dependencies is None else tuple(d.name for d in u.dependencies))
    return info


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
        d = tempfile.mkdtemp(prefix=f"cosim-{path.stem}-")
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
