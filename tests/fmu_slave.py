"""One FMU instance of either FMI version, driven by hand in this process (imported as
`fmu_slave`; tests/ is on sys.path): cosim's Instance (logging, the pythonfmu free rule) over
fmpy's FMU2Slave or FMU3Slave, with values got and set by variable name."""

from __future__ import annotations

import itertools

from cosim.enums import resolve
from cosim.fmu import Instance, read_model_info

_NAMES = itertools.count()
# FMI type -> the FMU2Slave / FMU3Slave method suffix that moves it
ACCESSORS = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String",
             "Float64": "Float64", "Int32": "Int32"}


class Slave:
    def __init__(self, path):
        self.info = read_model_info(path)
        self.inst = Instance(f"slave{next(_NAMES)}", self.info)
        self.inst.instantiate()
        self.fmu = self.inst.slave
        self.vars = self.info.variables
        self.t = 0.0

    def names(self, causality: str) -> list[str]:
        return [v.name for v in self.info.by_causality(causality)]

    def get(self, name: str):
        v = self.vars[name]
        return getattr(self.fmu, f"get{self._accessor(v)}")([v.vr])[0]

    def set(self, name: str, value) -> None:
        """An Enumeration also by item name (cosim/enums.py resolves it)."""
        v = self.vars[name]
        value, why = resolve(v, value)
        if why:
            raise ValueError(f"{name}: {why}")
        getattr(self.fmu, f"set{self._accessor(v)}")([v.vr], [value])

    def _accessor(self, v) -> str:
        if v.type == "Enumeration":     # FMI 2 sets it as an Integer, FMI 3 as an Int64
            return "Int64" if v.fmi == 3 else "Integer"
        return ACCESSORS[v.type]

    def init(self, **values) -> None:
        """Initialise at t = 0 with these parameter (or input) values."""
        if self.info.fmi == 3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        for name, value in values.items():
            self.set(name, value)
        self.fmu.exitInitializationMode()

    def step(self, h: float, n: int = 1) -> None:
        """n communication steps of h (the time advanced as a host does, t += h)."""
        for _ in range(n):
            self.fmu.doStep(self.t, h)
            self.t += h

    def outputs(self) -> dict:
        return {name: self.get(name) for name in self.names("output")}

    def free(self) -> None:
        self.inst.free()
