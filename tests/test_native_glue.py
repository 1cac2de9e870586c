"""The FMI 2 co-simulation glue (models/native/fmi2/fmi2_glue.c over models/native/glue/core.c),
compiled with the strict flags together with a toy model (tests/native_glue/Toy.c,
variables.h) into an FMU in a tmp dir and driven through fmpy: values and steps, refused
calls and their messages, model errors, reset, independent instances, FMU states and their
serialisation, the host's allocator, and a warning-free mingw build."""

from __future__ import annotations

import ctypes
import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2DoStepStatus,
    fmi2LastSuccessfulTime,
    fmi2PendingStatus,
    fmi2Terminated,
)
from tolerances import assert_close_rel, sum_ulps

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
GLUE = ROOT / "models" / "native" / "fmi2" / "fmi2_glue.c"
CORE = ROOT / "models" / "native" / "glue"
TOY_DIR = HERE / "native_glue"
INCLUDES = [CORE, ROOT / "models" / "native" / "src", TOY_DIR,
            Path(fmpy.__file__).parent / "c-code"]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"]
SOURCES = [TOY_DIR / "Toy.c", GLUE, CORE / "core.c"]
GUID = re.search(r'#define MODEL_GUID "([^"]+)"', (TOY_DIR / "variables.h").read_text())[1]

# name: (vr, type, causality, variability, initial, start) -- as in tests/native_glue/variables.h
VARS = {
    "gain": (0, "Real", "parameter", "fixed", "exact", 2.0),
    "n": (1, "Integer", "parameter", "fixed", "exact", 10),
    "flag": (2, "Boolean", "parameter", "fixed", "exact", False),
    "label": (3, "String", "parameter", "fixed", "exact", "toy"),
    "u": (4, "Real", "input", "continuous", None, 1.0),
    "y": (5, "Real", "output", "continuous", "calculated", None),
    "count": (6, "Integer", "output", "discrete", "calculated", None),
    "tag": (7, "String", "output", "discrete", "calculated", None),
}
CS_FUNCTIONS = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance
SetupExperiment EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger
GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate
SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative
SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus
GetIntegerStatus GetBooleanStatus GetStringStatus""".split()

# --- logging. FMI 2 hands the logger its message as a printf format; the glue escapes every
# '%', so formatting it without arguments gives the message, which is what _log_message does.
# (fmpy's formatting proxy is not used: it keeps one Python logger per process, the last one
# registered, and cosim's master registers its own at import.)
LOG: list[tuple[str, int, str, str]] = []
RAW: list[str] = []


def _log_message(env, name, status, category, message):
    RAW.append(message.decode())
    LOG.append((name.decode(), status, category.decode(), RAW[-1].replace("%%", "%")))


_LOGGER = fmi2CallbackLoggerTYPE(_log_message)


def host_callbacks() -> fmi2CallbackFunctions:
    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb


def compile_toy(cc: str, out: Path, *flags: str) -> subprocess.CompletedProcess:
    cmd = [cc, *STRICT, *flags, *(f"-I{d}" for d in INCLUDES), "-o", str(out),
           *map(str, SOURCES), "-lm"]
    return subprocess.run(cmd, capture_output=True, text=True)


def model_description() -> str:
    rows, outputs = [], []
    for index, (name, (vr, typ, causality, variability, initial, start)) in \
            enumerate(VARS.items(), start=1):
        attrs = f'name="{name}" valueReference="{vr}" causality="{causality}" ' \
                f'variability="{variability}"' + (f' initial="{initial}"' if initial else "")
        if start is None:
            elem = f"<{typ}/>"
        else:
            text = str(start).lower() if isinstance(start, bool) else str(start)
            elem = f'<{typ} start="{text}"/>'
        rows.append(f"    <ScalarVariable {attrs}>{elem}</ScalarVariable>")
        if causality == "output":
            outputs.append(f'      <Unknown index="{index}"/>')
    unknowns = "\n".join(outputs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Toy" guid="{GUID}"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Toy" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <LogCategories>
    <Category name="logStatusWarning"/>
    <Category name="logStatusError"/>
    <Category name="logAll"/>
  </LogCategories>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{unknowns}
    </Outputs>
    <InitialUnknowns>
{unknowns}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


@pytest.fixture(scope="module")
def toy_fmu(tmp_path_factory):
    """(fmu path, unzip dir, library path) of the Toy FMU, built with the strict flags."""
    header = (TOY_DIR / "variables.h").read_text()
    for name, (vr, *_) in VARS.items():
        assert re.search(rf"#define VR_{name} {vr}\b", header), f"VARS and variables.h: {name}"
    tmp = tmp_path_factory.mktemp("native_glue")
    lib = tmp / "Toy.so"
    res = compile_toy("gcc", lib, "-fPIC", "-shared", "-fvisibility=hidden")
    assert res.returncode == 0 and not res.stderr, f"gcc (strict) failed:\n{res.stderr}"
    fmu = tmp / "Toy.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", model_description())
        z.write(lib, "binaries/linux64/Toy.so")
    unzip = tmp / "unzipped"
    fmpy.extract(fmu, unzip)
    return fmu, unzip, unzip / "binaries" / "linux64" / "Toy.so"


@pytest.fixture
def log():
    LOG.clear()
    RAW.clear()
    return LOG


@pytest.fixture
def make(toy_fmu, log):
    """make(name, callbacks=None) -> an instantiated FMU2Slave of Toy, freed after the test."""
    slaves = []

    def make_slave(name: str = "toy", callbacks=None, logging_on: bool = False) -> FMU2Slave:
        s = FMU2Slave(guid=GUID, unzipDirectory=str(toy_fmu[1]), modelIdentifier="Toy",
                      instanceName=name)
        s.instantiate(callbacks=callbacks or host_callbacks(), loggingOn=logging_on)
        slaves.append(s)
        return s

    yield make_slave
    for s in slaves:
        s.freeInstance()


def set_var(s: FMU2Slave, name: str, value) -> None:
    vr, typ = VARS[name][:2]
    getattr(s, f"set{typ}")([vr], [value])


def get_var(s: FMU2Slave, name: str):
    vr, typ = VARS[name][:2]
    value = getattr(s, f"get{typ}")([vr])[0]
    return value.decode() if typ == "String" else value     # fmpy returns bytes


def initialize(s: FMU2Slave, start: float = 0.0, **params) -> None:
    s.setupExperiment(startTime=start)
    for name, value in params.items():
        set_var(s, name, value)
    s.enterInitializationMode()
    s.exitInitializationMode()


def outputs(s: FMU2Slave) -> tuple:
    return get_var(s, "y"), get_var(s, "count"), get_var(s, "tag")


def run(s: FMU2Slave, k0: int, k1: int, h: float = 0.01) -> list[tuple]:
    """Steps k0..k1-1 on the grid t = k*h with input u = sin(k); the outputs after each."""
    rows = []
    for k in range(k0, k1):
        set_var(s, "u", math.sin(k))
        s.doStep(k * h, h)
        rows.append(outputs(s))
    return rows


def refused(fn, *words: str, status: int = 3) -> str:
    """fn() must fail with status (Error) and log, at that status, a message with all words."""
    LOG.clear()
    with pytest.raises(FMICallException) as e:
        fn()
    assert e.value.status == status
    msgs = [m for (_, st, _, m) in LOG if st == status]
    assert msgs, f"nothing logged for {e.value}"
    assert all(w in msgs[-1] for w in words), f"{words} not in {msgs[-1]!r}"
    return msgs[-1]


def test_strict_build_exports_only_fmi_and_writes_no_globals(toy_fmu, tmp_path):
    lib = ctypes.CDLL(str(toy_fmu[2]))
    missing = [f for f in CS_FUNCTIONS if not hasattr(lib, f"fmi2{f}")]
    assert not missing, f"not exported: {missing}"
    for hidden in ("model_initialize", "model_do_step", "MODEL_STATE_SIZE"):
        assert not hasattr(lib, hidden), f"{hidden} is exported"
    # no writable data: every instance lives on the heap (const tables are in read-only data)
    for src in SOURCES:
        obj = tmp_path / f"{src.stem}.o"
        res = subprocess.run(["gcc", *STRICT, "-fPIC", "-c", *(f"-I{d}" for d in INCLUDES),
                              "-o", str(obj), str(src)], capture_output=True, text=True)
        assert res.returncode == 0 and not res.stderr, res.stderr
        sections = subprocess.run(["size", "-A", str(obj)], capture_output=True, text=True,
                                  check=True).stdout
        for sec in (".data", ".bss"):
            m = re.search(rf"^{re.escape(sec)}\s+(\d+)", sections, re.M)
            assert m is None or int(m[1]) == 0, f"{src.name} has {sec}:\n{sections}"


def test_values_and_steps(make, log):
    s = make()
    assert s.getVersion() == "2.0" and s.getTypesPlatform() == "default"
    assert [get_var(s, n) for n in ("gain", "n", "flag", "label", "u")] == \
        [2.0, 10, False, "toy", 1.0]
    initialize(s, gain=3.0, n=5, label="abc")
    assert outputs(s) == (0.0, 5, "abc#5")
    total = 0.0
    for k in range(10):
        set_var(s, "u", 0.5 * k)
        s.doStep(k * 0.1, 0.1)
        total += 3.0 * (0.5 * k) * 0.1      # the model's own sum, in the same order
    assert outputs(s) == (total, 15, "abc#15")
    # the host's k h plus h: two roundings
    assert_close_rel(s.getRealStatus(fmi2LastSuccessfulTime), 1.0, 2, what="last time")
    assert s.getBooleanStatus(fmi2Terminated) is False
    for kind_call in (lambda: s.getStatus(fmi2DoStepStatus),
                      lambda: s.getStringStatus(fmi2PendingStatus),
                      lambda: s.getIntegerStatus(fmi2DoStepStatus),
                      lambda: s.getRealStatus(fmi2DoStepStatus)):
        with pytest.raises(FMICallException) as e:
            kind_call()
        assert e.value.status == 2          # fmi2Discard
    s.terminate()
    assert get_var(s, "y") == total         # getters still work after fmi2Terminate
    assert not [m for m in log if m[1] >= 3]

    t = make("negated")
    initialize(t, flag=True, gain=1.0, n=0)
    set_var(t, "u", 2.0)
    t.doStep(0.0, 0.25)
    assert outputs(t) == (-0.5, 1, "toy#1")


def test_simulate_fmu(toy_fmu, make, log):
    """fmpy's whole co-simulation loop, on instances with this module's logger."""
    res = fmpy.simulate_fmu(str(toy_fmu[0]), fmu_instance=make("sim"), stop_time=1.0,
                            output_interval=0.1, start_values={"gain": 3.0, "u": 2.0},
                            output=["y", "count"])
    assert res["time"][-1] == pytest.approx(1.0)
    assert_close_rel(res["y"][-1], 6.0, sum_ulps(20), what="y")   # a 20-step sum
    assert res["count"][-1] == 20
    with pytest.raises(FMICallException):
        fmpy.simulate_fmu(str(toy_fmu[0]), fmu_instance=make("bad"), stop_time=1.0,
                          start_values={"gain": 0.0})
    assert log == [("bad", 3, "logStatusError", "Toy: parameter gain = 0 must be > 0")]


def test_refused_gets_and_sets(make, log):
    s = make("strict")
    vr = lambda name: VARS[name][0]  # noqa: E731
    refused(lambda: s.setInteger([vr("gain")], [1]), "gain", "type Real, not Integer")
    refused(lambda: s.getBoolean([vr("n")]), "n", "type Integer, not Boolean")
    refused(lambda: s.setReal([99], [1.0]), "value reference 99", "8 variables")
    refused(lambda: s.getReal([8]), "value reference 8")
    refused(lambda: s.setReal([vr("y")], [1.0]), "y", "output")
    refused(lambda: s.setString([vr("tag")], ["x"]), "tag", "output")
    refused(lambda: s.setString([vr("label")], ["x" * 128]), "label", "longer than 127")
    set_var(s, "label", "x" * 127)          # the longest allowed
    assert get_var(s, "label") == "x" * 127
    # a refused call changes nothing, even when only its last reference is wrong
    refused(lambda: s.setReal([vr("gain"), vr("y")], [7.0, 1.0]), "y")
    assert get_var(s, "gain") == 2.0
    refused(lambda: s.doStep(0.0, 0.1), "fmi2DoStep", "instantiated")
    initialize(s, label="ok")
    refused(lambda: s.setReal([vr("gain")], [5.0]), "parameter gain", "fixed")
    refused(lambda: s.setBoolean([vr("flag")], [True]), "parameter flag", "fixed")
    set_var(s, "u", 4.0)                    # inputs stay settable
    refused(lambda: s.setupExperiment(startTime=0.0), "fmi2SetupExperiment")
    # the instance is still usable after refused calls
    s.doStep(0.0, 0.5)
    assert outputs(s) == (4.0, 11, "ok#11")
    assert {m[0] for m in log} == {"strict"}
    assert {m[2] for m in log if m[1] == 3} == {"logStatusError"}


def test_bad_parameter_and_error_state(make, log):
    s = make("bad")
    s.setupExperiment(startTime=0.0)
    set_var(s, "gain", -1.5)
    s.enterInitializationMode()
    msg = refused(s.exitInitializationMode, "gain")
    assert msg == "Toy: parameter gain = -1.5 must be > 0"
    assert log[-1] == ("bad", 3, "logStatusError", msg)
    # error state: only getters, Reset, FreeInstance
    refused(lambda: s.doStep(0.0, 0.1), "fmi2DoStep", "error")
    refused(lambda: set_var(s, "u", 1.0), "fmi2SetReal", "error")
    refused(s.getFMUstate, "fmi2GetFMUstate", "error")
    refused(s.terminate, "fmi2Terminate", "error")
    assert get_var(s, "gain") == -1.5
    s.reset()
    assert get_var(s, "gain") == 2.0
    initialize(s, gain=1.0)
    s.doStep(0.0, 0.1)
    assert get_var(s, "count") == 11
    # a model failure while stepping puts the instance into the error state too
    set_var(s, "u", math.nan)
    refused(lambda: s.doStep(0.1, 0.1), "Toy: input u = nan", "not finite")
    refused(lambda: s.doStep(0.1, 0.1), "error")
    assert get_var(s, "count") == 11


def test_refused_steps_and_unsupported_functions(make, log):
    s = make()
    initialize(s)
    for h in (0.0, -0.1, math.nan, math.inf):
        refused(lambda h=h: s.doStep(0.0, h), "step size")
    refused(lambda: s.doStep(math.nan, 0.1), "finite")
    refused(lambda: s.doStep(0.5, 0.1), "communication point 0.5", "t = 0")
    s.doStep(0.0, 0.1)                      # none of the above changed the instance
    s.doStep(0.1 * (1 + 1e-15), 0.1)        # a rounding difference is no error
    refused(s.cancelStep, "fmi2CancelStep", "not supported")
    refused(lambda: s.getDirectionalDerivative([5], [4], [1.0]), "not supported")
    refused(lambda: s.setRealInputDerivatives([4], [1], [1.0]), "not supported")
    refused(lambda: s.getRealOutputDerivatives([5], [1]), "not supported")
    assert get_var(s, "count") == 12
    s.terminate()
    refused(lambda: s.doStep(0.2, 0.1), "terminated")


def test_reset_and_rerun_is_identical(make, log):
    s = make()
    initialize(s, start=1.0, gain=1.25, n=3, label="r")
    first = run(s, 100, 150)
    s.reset()
    assert [get_var(s, n) for n in ("gain", "n", "label", "u", "y")] == \
        [2.0, 10, "toy", 1.0, 0.0]
    initialize(s, start=1.0, gain=1.25, n=3, label="r")
    assert run(s, 100, 150) == first
    assert first[-1][1] == 53


def test_two_instances_are_independent(make, log):
    a, b = make("a"), make("b")
    initialize(a, gain=1.0, label="A")
    initialize(b, gain=7.0, n=0, label="B", flag=True)
    ra, rb = [], []
    for k in range(20):                     # interleaved
        ra += run(a, k, k + 1)
        rb += run(b, k, k + 1)
    alone_a, alone_b = make("a2"), make("b2")
    initialize(alone_a, gain=1.0, label="A")
    initialize(alone_b, gain=7.0, n=0, label="B", flag=True)
    assert run(alone_a, 0, 20) == ra and run(alone_b, 0, 20) == rb
    assert ra[-1][1:] == (30, "A#30") and rb[-1][1:] == (20, "B#20")
    refused(lambda: b.setReal([99], [0.0]), "99")
    assert LOG[-1][0] == "b"


def test_fmu_state_restores_the_run_bit_for_bit(make, log):
    s = make()
    initialize(s, gain=0.3, label="st")
    run(s, 0, 7)
    state = s.getFMUstate()
    ahead = run(s, 7, 20)
    t_ahead = s.getRealStatus(fmi2LastSuccessfulTime)
    s.setFMUstate(state)
    assert_close_rel(s.getRealStatus(fmi2LastSuccessfulTime), 0.07, 2, what="last time")
    assert run(s, 7, 20) == ahead
    assert s.getRealStatus(fmi2LastSuccessfulTime) == t_ahead
    # fmi2GetFMUstate on an existing state overwrites it
    s.fmi2GetFMUstate(s.component, ctypes.byref(state))
    run(s, 20, 25)
    s.setFMUstate(state)
    assert get_var(s, "count") == 30
    s.freeFMUstate(state)
    assert not state.value
    # a state taken before initialisation brings the instance back to that phase
    fresh = make("fresh")
    before = fresh.getFMUstate()
    initialize(fresh)
    fresh.setFMUstate(before)
    refused(lambda: fresh.doStep(0.0, 0.1), "instantiated")
    fresh.freeFMUstate(before)


def test_serialized_state_round_trip_and_refusals(make, log):
    s = make("src")
    initialize(s, gain=2.5, n=1, label="ser")
    run(s, 0, 10)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    ahead = run(s, 10, 30)

    d = make("dst")                         # another instance, only instantiated
    restored = d.deSerializeFMUstate(blob)
    d.setFMUstate(restored)
    d.freeFMUstate(restored)
    assert run(d, 10, 30) == ahead
    assert d.serializeFMUstate(d.getFMUstate()) == s.serializeFMUstate(s.getFMUstate())

    guid_at = blob.index(GUID.encode())
    header_word = 8 + 4 * 2                 # N_VARIABLES, after magic, format, GUID length
    bad = {
        "magic": (b"X" + blob[1:], "not a serialized FMU state"),
        "size": (blob[:-1], f"{len(blob) - 1} bytes", f"expects {len(blob)}"),
        "guid": (blob[:guid_at + 1] + b"0" + blob[guid_at + 2:], "another FMU", GUID),
        "word": (blob[:header_word] + (99).to_bytes(4, "little") + blob[header_word + 4:],
                 "N_VARIABLES is 99 in the state, 8"),
    }
    for _, (data, *words) in bad.items():
        refused(lambda data=data: d.deSerializeFMUstate(data), "fmi2DeSerializeFMUstate",
                *words)


def test_host_allocator_balanced_and_logging_switch(toy_fmu, make, log):
    live: set[int] = set()

    def allocate(nobj, size):
        p = calloc(nobj, size)
        live.add(p)
        return p

    def release(p):
        live.discard(p)
        free(p)

    cb = host_callbacks()
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(allocate)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(release)
    s = make("alloc", callbacks=cb, logging_on=True)
    assert len(live) == 3                   # instance, its name, the state block
    assert any(m[2] == "logAll" and "fmi2Instantiate" in m[3] for m in log)
    initialize(s)
    states = [s.getFMUstate() for _ in range(3)]
    assert len(live) == 6
    for st in states:
        s.freeFMUstate(st)
    s.setDebugLogging(False, [])
    LOG.clear()
    s.reset()
    assert not log                          # logAll off
    s.setDebugLogging(True, ["logAll"])
    s.reset()
    assert [m[2] for m in log] == ["logAll"]
    LOG.clear()
    s.setDebugLogging(False, ["logNonsense", "logStatusError"])     # fmpy: Warning is no error
    assert log == [("alloc", 1, "logStatusWarning",
                    "fmi2SetDebugLogging: unknown log category 'logNonsense' ignored")]
    s.freeInstance()
    assert not live
    s.freeInstance = lambda: None           # already freed: the fixture must not free again


def test_raw_calls_null_pointers_and_refused_instantiation(toy_fmu, log):
    lib = ctypes.CDLL(str(toy_fmu[2]))
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                    ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int,
                                    ctypes.c_int]
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    lib.fmi2SetReal.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                                ctypes.POINTER(ctypes.c_double)]
    for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Reset",
                 "fmi2Terminate", "fmi2CancelStep", "fmi2FreeInstance", "fmi2SetupExperiment"):
        getattr(lib, name).argtypes = [ctypes.c_void_p] + (
            [ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_double]
            if name == "fmi2SetupExperiment" else [])
    # NULL instance pointers
    assert lib.fmi2DoStep(None, 0.0, 0.1, 1) == 3
    assert lib.fmi2Reset(None) == 3 and lib.fmi2CancelStep(None) == 3
    assert lib.fmi2SetReal(None, None, 0, None) == 3
    lib.fmi2FreeInstance(None)
    # NULL callbacks, and callbacks without a logger: errors are returned, nothing crashes
    guid = GUID.encode()
    assert lib.fmi2Instantiate(b"x", 1, b"{wrong}", b"", None, 0, 0) is None
    assert lib.fmi2Instantiate(b"x", 0, guid, b"", None, 0, 0) is None
    empty = fmi2CallbackFunctions()
    for callbacks in (None, ctypes.addressof(empty)):
        c = lib.fmi2Instantiate(b"raw", 1, guid, b"", callbacks, 0, 1)
        assert c
        vr, gain = (ctypes.c_uint * 1)(99), (ctypes.c_double * 1)(-1.0)
        assert lib.fmi2SetReal(c, vr, 1, gain) == 3
        vr[0] = VARS["gain"][0]
        assert lib.fmi2SetReal(c, vr, 1, gain) == 0
        assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
        assert lib.fmi2EnterInitializationMode(c) == 0
        assert lib.fmi2ExitInitializationMode(c) == 3
        assert lib.fmi2Reset(c) == 0
        lib.fmi2FreeInstance(c)
    # refused instantiation is logged; a '%' in a message reaches the host as written
    cb = host_callbacks()
    ptr = ctypes.addressof(cb)
    assert lib.fmi2Instantiate(b"w", 1, b"{%s%n%d}", b"", ptr, 0, 0) is None
    assert log[-1] == ("w", 3, "logStatusError",
                       f"Toy: wrong GUID {{%s%n%d}} (this binary is {GUID})")
    assert "{%%s%%n%%d}" in RAW[-1]         # escaped: safe as the printf format it is
    assert lib.fmi2Instantiate(b"me", 0, guid, b"", ptr, 0, 0) is None
    assert "co-simulation only" in log[-1][3] and log[-1][0] == "me"


def test_mingw_cross_compile_is_warning_free(tmp_path):
    cc = shutil.which("x86_64-w64-mingw32-gcc")
    if cc is None:
        pytest.fail("x86_64-w64-mingw32-gcc is missing: install it (Debian: apt-get install "
                    "gcc-mingw-w64-x86-64) to check the Windows build of the FMI 2 glue")
    dll = tmp_path / "Toy.dll"
    res = compile_toy(cc, dll, "-shared")
    assert res.returncode == 0 and not res.stderr, f"mingw (strict) failed:\n{res.stderr}"
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if objdump:
        table = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True,
                               check=True).stdout
        exported = set(re.findall(r"\]\s+(fmi2\w+)", table))
        assert exported == {f"fmi2{f}" for f in CS_FUNCTIONS}
