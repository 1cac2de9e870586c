"""Shared FMI glue for the project's pythonfmu models: variables registered from the one
declaration (models/interface.py), grouped array ports, and lean get/set. No physics here.

A model script subclasses `Model` under the name `Fmi2Slave` (pythonfmu's loader finds the
class with the regex `class X(Fmi2Slave):`); its class name picks its interface. It sets
itself up in `initialize` (at fmi2ExitInitializationMode), after which the parameters'
physical ranges (interface.RANGES) are checked. Plain
variables become attributes; each group of consecutive Reals (the 12 coil channels, the
pose, ...) becomes one list `self._<group>`, to be read or written whole in do_step. A choice
parameter (an FMI Enumeration) is registered as an Integer holding its item's value (pythonfmu
has no Enumeration; models/build.py declares it in the model description), checked before
`initialize`, and read by name with `self.choice(name)`.
"""

from __future__ import annotations

from interface import AUTHOR, INTERFACES, choice_error, range_error
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment

KINDS = {"Real": Real, "Integer": Integer, "Enumeration": Integer, "Boolean": Boolean,
         "String": String}
CAUSALITIES = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
               "output": Fmi2Causality.output}
VARIABILITIES = {"fixed": Fmi2Variability.fixed, "continuous": Fmi2Variability.continuous,
                 "discrete": Fmi2Variability.discrete}


class Model(Fmi2Slave):
    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        iface = INTERFACES[cls.__name__]
        cls.author = AUTHOR
        cls.description = iface.description
        cls.default_experiment = DefaultExperiment(start_time=0.0, stop_time=iface.stop_time,
                                                   step_size=iface.step_size)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._get = {Real: {}, Integer: {}, Boolean: {}, String: {}}
        self._set = {Real: {}, Integer: {}, Boolean: {}, String: {}}
        lists = {g: [0.0] * len(vs) for g, vs in INTERFACES[type(self).__name__].groups().items()}
        index = dict.fromkeys(lists, 0)
        for v in INTERFACES[type(self).__name__].variables:
            getter = setter = None
            if v.group:
                values, j = lists[v.group], index[v.group]
                index[v.group] += 1
                getter = lambda values=values, j=j: values[j]  # noqa: E731
                if v.causality == "input":
                    setter = lambda x, values=values, j=j: values.__setitem__(j, x)  # noqa: E731
            else:
                setattr(self, v.name, v.start_value)
            self._register(v, getter, setter)
        for g, values in lists.items():
            setattr(self, f"_{g}", values)
        self._items = {v.name: v.items for v in INTERFACES[type(self).__name__].variables
                       if v.choice}

    def exit_initialization_mode(self):
        """The model's own checks and set-up, then the physical ranges: a value the physics
        takes but its range refuses fails here (the same order as the native flavour)."""
        iface = INTERFACES[type(self).__name__]
        why = choice_error(iface, {v.name: getattr(self, v.name) for v in iface.variables
                                   if v.choice})
        if why:
            fail(iface.name, why)
        try:
            self.initialize()
        except ArithmeticError:     # an absurd value overflowed before its range was read
            self._check_ranges()
            raise
        self._check_ranges()

    def choice(self, name: str) -> str:
        """The item name of a choice parameter (its value checked at initialisation)."""
        return self._items[name][getattr(self, name) - 1]

    def _check_ranges(self):
        iface = INTERFACES[type(self).__name__]
        why = range_error(iface, {v.name: getattr(self, v.name) for v in iface.variables
                                  if v.min is not None})
        if why:
            fail(iface.name, why)

    def _register(self, v, getter, setter):
        kind = KINDS[v.type]
        var = kind(v.name, causality=CAUSALITIES[v.causality],
                   variability=VARIABILITIES[v.variability], description=v.description,
                   getter=getter, setter=setter)
        self.register_variable(var)
        self._get[kind][var.value_reference] = var.getter
        if var.setter is not None:
            self._set[kind][var.value_reference] = var.setter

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
