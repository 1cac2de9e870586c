"""Shared FMI glue for the project's pythonfmu models: variable declaration with units
and descriptions, grouped array ports, and lean get/set. No physics here.

Each model declares its variables through `parameter`, `input`, `output` (or the *_group
forms for the 12 coil channels); `self.meta` keeps name -> (unit, description), which the
build writes into modelDescription.xml (pythonfmu itself has no units).
"""

from __future__ import annotations

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment

from maglev.params import PAPER_SCENARIO

KINDS = {float: Real, int: Integer, bool: Boolean, str: String}
COILS = tuple(f"{u}{j}" for u in "ABCD" for j in (1, 2, 3))   # the port contract's order
LIFT_COILS = COILS[0:3] + COILS[6:9]                           # units A and C



def paper_experiment(stop_time: float) -> DefaultExperiment:
    """The DefaultExperiment of the project's FMUs: from 0, the paper's 10 us sample."""
    return DefaultExperiment(start_time=0.0, stop_time=stop_time, step_size=PAPER_SCENARIO.dt)


# pythonfmu's loader finds the model class with the regex `class X(Fmi2Slave):`, so each
# model script imports this base class under that name.


class Model(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.meta: dict[str, tuple[str | None, str]] = {}
        self._get = {Real: {}, Integer: {}, Boolean: {}, String: {}}
        self._set = {Real: {}, Integer: {}, Boolean: {}, String: {}}

    # --- declaration ----------------------------------------------------------------
    def _declare(self, name, start, causality, variability, unit, description,
                 getter=None, setter=None):
        kind = KINDS[type(start)]
        if getter is None:
            setattr(self, name, start)
        var = kind(name, causality=causality, variability=variability,
                   description=description, getter=getter, setter=setter)
        self.register_variable(var)
        self.meta[name] = (unit if kind is Real else None, description)
        self._get[kind][var.value_reference] = var.getter
        if var.setter is not None:
            self._set[kind][var.value_reference] = var.setter

    def parameter(self, name, start, unit, description):
        self._declare(name, start, Fmi2Causality.parameter, Fmi2Variability.fixed, unit,
                      description)

    def input(self, name, start, unit, description):
        var = Fmi2Variability.continuous if isinstance(start, float) else \
            Fmi2Variability.discrete
        self._declare(name, start, Fmi2Causality.input, var, unit, description)

    def output(self, name, start, unit, description):
        var = Fmi2Variability.continuous if isinstance(start, float) else \
            Fmi2Variability.discrete
        self._declare(name, start, Fmi2Causality.output, var, unit, description)

    def _group(self, names, causality, units, description):
        values = [0.0] * len(names)
        if isinstance(units, str):
            units = [units] * len(names)
        if isinstance(description, str):
            description = [description.format(name=n) for n in names]
        var = Fmi2Variability.continuous
        for j, (name, unit, desc) in enumerate(zip(names, units, description, strict=True)):
            setter = (lambda v, j=j: values.__setitem__(j, v)) \
                if causality == Fmi2Causality.input else None
            self._declare(name, 0.0, causality, var, unit, desc,
                          getter=lambda j=j: values[j], setter=setter)
        return values

    def input_group(self, names, units, description) -> list:
        """Real inputs backed by one list (read it whole in do_step); `description` is one
        text (it may hold {name}) or one per name; `units` is one unit or one per name."""
        return self._group(names, Fmi2Causality.input, units, description)

    def output_group(self, names, units, description) -> list:
        """Real outputs backed by one list (write it with lst[:] = values)."""
        return self._group(names, Fmi2Causality.output, units, description)

    # --- lean get/set (pythonfmu's loop type-checks every variable) -----------------------
    def get_real(self, vrs):
        g = self._get[Real]
        return [g[vr]() for vr in vrs]

    def set_real(self, vrs, values):
        s = self._set[Real]
        for vr, v in zip(vrs, values, strict=True):
            s[vr](v)

    def get_integer(self, vrs):
        g = self._get[Integer]
        return [int(g[vr]()) for vr in vrs]

    def set_integer(self, vrs, values):
        s = self._set[Integer]
        for vr, v in zip(vrs, values, strict=True):
            s[vr](int(v))

    def get_boolean(self, vrs):
        g = self._get[Boolean]
        return [bool(g[vr]()) for vr in vrs]

    def set_boolean(self, vrs, values):
        s = self._set[Boolean]
        for vr, v in zip(vrs, values, strict=True):
            s[vr](bool(v))

    def get_string(self, vrs):
        g = self._get[String]
        return [str(g[vr]()) for vr in vrs]

    def set_string(self, vrs, values):
        s = self._set[String]
        for vr, v in zip(vrs, values, strict=True):
            s[vr](str(v))


def fail(model: str, message: str):
    """Raise the error an FMU reports for bad parameters (the host sees its message)."""
    raise ValueError(f"{model}: {message}")
