"""Helpers shared by several test modules (imported as `helpers`; tests/ is on sys.path):
an FMU instance in this process (Host), the ctypes plumbing of the C test library
(physics_lib in conftest.py: arr, ptr, pvec, msgbuf), and the master tests' two-FMU chain."""

from __future__ import annotations

import ctypes

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi2 import calloc as fmi_calloc
from fmpy.fmi2 import free as fmi_free

from maglev.params import COIL_MODELS, FIELD_MODELS, PAPER


# --- an FMI 2 FMU instance through fmpy ------------------------------------------------------
class Host:
    """One FMU instance through fmpy's FMU2Slave, with its log messages kept."""

    def __init__(self, path, name="inst"):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(
            lambda env, n, status, cat, msg: self.messages.append((status, msg.decode())))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmi_calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmi_free)
        self._cb = cb
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=True)

    def init(self, **values):
        self.t = 0.0
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for k, v in values.items():
            var = self.vr[k]
            if var.type == "Enumeration" and isinstance(v, str):    # by item name
                v = item_value(var, v)
            {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
             "Enumeration": self.fmu.setInteger, "Boolean": self.fmu.setBoolean,
             "String": self.fmu.setString}[var.type]([var.valueReference], [v])
        self.fmu.exitInitializationMode()

    def get(self, name):
        return self.fmu.getReal([self.vr[name].valueReference])[0]

    def run(self, n, h=1e-5):
        """n steps on from where the instance is (the native glue refuses other times)."""
        for _ in range(n):
            self.fmu.doStep(self.t, h)
            self.t += h


def item_value(variable, name: str) -> int:
    """The value of an FMPy Enumeration variable's item `name`."""
    return next(int(i.value) for i in variable.declaredType.items if i.name == name)


def choice_values(fmu, values: dict) -> dict:
    """start_values for fmpy.simulate_fmu with choice parameters given by item name: the
    names turned into their values (fmpy sets Enumerations by value only)."""
    md = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    return {k: item_value(md[k], v) if md[k].type == "Enumeration" and isinstance(v, str)
            else v for k, v in values.items()}


# --- the C test library's arguments ----------------------------------------------------------
D = ctypes.POINTER(ctypes.c_double)
# the parameter vector of tests/native_physics/testapi.c; a model name passes as its index
PARAM_ORDER = ("tau", "K_f0", "K2", "K3", "m", "g", "R", "n_turns", "h_coil", "L_side",
               "c_bundle", "side_spacing", "Y0", "X0", "Ixx", "Iyy", "Izz", "field_model",
               "halbach_order", "coil_model")
MODEL_NAMES = {"field_model": FIELD_MODELS, "coil_model": COIL_MODELS}


def arr(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def ptr(a: np.ndarray):
    return a.ctypes.data_as(D)


def pvec(params=PAPER) -> np.ndarray:
    return arr([float(MODEL_NAMES[n].index(getattr(params, n)) if n in MODEL_NAMES
                      else getattr(params, n)) for n in PARAM_ORDER])


def plant_rows(pl, currents, h: float) -> np.ndarray:
    """A Python Plant stepped with currents[k] for each row, each row in the order the C
    plant test runner (t_plant_run) writes it: q, qd, u, i, wrench, contact, v_impact,
    touchdowns."""
    rows = np.zeros((len(currents), 45))
    for k in range(len(currents)):
        pl.step(currents[k], h)
        mv = pl.mover
        rows[k] = [*mv.q, *mv.qd, *pl.u, *pl.i, *pl.wrench, mv.contact, mv.v_impact,
                   mv.touchdowns]
    return rows


def msgbuf():
    return ctypes.create_string_buffer(1024)


# --- the master tests' scenario of two tiny FMUs (tests/master_fmus) --------------------------
H = 0.1
N = 10


def chain(algorithm="gauss-seidel", order=None, events=(), decimation=1, **exp):
    """src (Ramp, gain 2, offset 1) -> g (Gain, k 3), y -> u, count -> n, high -> b; N steps
    of H (for the master_scenario fixture, which puts in the test FMUs' paths)."""
    doc = {
        "format": "1.0",
        "fmus": {
            "src": {"path": "Ramp", "parameters": {"gain": 2.0, "offset": 1.0,
                                                   "label": "a string parameter"}},
            "g": {"path": "Gain", "parameters": {"k": 3.0, "v": 0.0, "w": 0.0,
                                                 "enable": True}},
        },
        "connections": [
            {"from": "src.y", "to": "g.u"},
            {"from": "src.count", "to": "g.n"},
            {"from": "src.high", "to": "g.b"},
        ],
        "experiment": {"start": 0.0, "stop": N * H, "step": H, "algorithm": algorithm, **exp},
        "events": list(events),
        "outputs": {"variables": ["src.y", "src.count", "src.high", "g.u", "g.y", "g.ny",
                                  "g.flag", "g.enable"], "decimation": decimation},
    }
    if order:
        doc["experiment"]["order"] = order
    return doc


def build_exit_check(out):
    """tests/native_host/exit_check.c compiled to `out` (a C host that loads an FMU, runs it
    and exits; its exit status says how the FMU's start or end went)."""
    import subprocess
    from pathlib import Path

    from models.build_native import fmi_headers

    src = Path(__file__).resolve().parent / "native_host" / "exit_check.c"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1",
                    f"-I{fmi_headers()}", str(src), "-o", str(out), "-ldl"], check=True,
                   capture_output=True, text=True)
    return out
