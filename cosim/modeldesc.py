"""An FMU's interface as the master needs it (FMI 2.0 or 3.0 co-simulation): its model
description read with FMPy and checked (read_model_info), its variables and capabilities.
Nothing is loaded or instantiated here (that is fmu.py's)."""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import fmpy

from .enums import items_of
from .fmi import KIND_OF_TYPE, KIND_OF_TYPE3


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
    shape: tuple = ()      # FMI 3 array dimensions: sizes or structural parameters' names
    items: tuple = ()      # an Enumeration's (name, value) items (cosim/enums.py)
    element: tuple = ()    # an array's element (cosim/arrays.py): (array name, flat index,
    #                        number of values); its vr is the array's

    @property
    def kind(self) -> str | None:
        """The value store a connection or recording of this variable uses; None for types
        the loop does not move (String, Binary, Clock, arrays: their elements move)."""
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


# one reading per FMU file and process: a sweep worker's next case, or a run after its check,
# does not parse the model description again (FMPy's validation: ~10 ms per FMU)
_READ: dict[tuple, ModelInfo] = {}


def read_model_info(path: str | os.PathLike, cosimulation: bool = True) -> ModelInfo:
    """Read an FMU's interface; raise FmuReadError with a readable message on any problem.
    cosimulation=False (cosim info) also reads a Model Exchange-only FMU. A file read before
    in this process, unchanged (the path as given, the working folder, the file's inode, size
    and modification time), gives the ModelInfo read then (the master never changes one)."""
    try:
        st = os.stat(path)
    except OSError:
        return _read_model_info(path, cosimulation)      # raises, saying why
    key = (os.fspath(path), os.getcwd(), st.st_ino, st.st_size, st.st_mtime_ns, cosimulation)
    info = _READ.get(key)
    if info is None:
        info = _READ[key] = _read_model_info(path, cosimulation)
    return info


def _read_model_info(path: str | os.PathLike, cosimulation: bool) -> ModelInfo:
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



__all__ = ["FmuReadError", "Variable", "ModelInfo", "unsafe_entry", "read_model_info"]
