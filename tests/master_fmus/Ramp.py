"""Test FMU: y = offset + gain * k after k steps (k = number of doStep calls).

Also: count (Integer) = k, high (Boolean) = k >= threshold, label (String parameter).
"""

from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String


class RealU(Real):
    """Real variable with a unit attribute (pythonfmu 0.7.0 has no unit support)."""

    def __init__(self, name, unit=None, **kwargs):
        super().__init__(name, **kwargs)
        self._unit = unit

    def to_xml(self):
        el = super().to_xml()
        if self._unit:
            el.find("Real").set("unit", self._unit)
        return el



def _add_unit_definitions(root, variables):
    """Declare the units used (fmpy's validation wants them in UnitDefinitions)."""
    units = sorted({v._unit for v in variables if getattr(v, "_unit", None)})
    if units:
        ud = Element("UnitDefinitions")
        for u in units:
            SubElement(ud, "Unit", name=u)
        root.insert(1, ud)  # right after <CoSimulation>
    return root


class Ramp(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.gain = 1.0
        self.offset = 0.0
        self.threshold = 3
        self.label = "ramp"
        self.y = 0.0
        self.count = 0
        self.high = False
        P, T, F = Fmi2Causality.parameter, Fmi2Variability.tunable, Fmi2Variability.fixed
        D = Fmi2Variability.discrete
        self.register_variable(Real("gain", causality=P, variability=T))
        self.register_variable(Real("offset", causality=P, variability=F))
        self.register_variable(Integer("threshold", causality=P, variability=T))
        self.register_variable(String("label", causality=P, variability=F))
        self.register_variable(RealU("y", unit="m", causality=Fmi2Causality.output))
        self.register_variable(Integer("count", causality=Fmi2Causality.output, variability=D))
        self.register_variable(Boolean("high", causality=Fmi2Causality.output, variability=D))


    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        return _add_unit_definitions(root, self.vars.values())
    def exit_initialization_mode(self):
        self.y = self.offset
        self.high = self.count >= self.threshold

    def do_step(self, current_time, step_size):
        self.count += 1
        self.y = self.offset + self.gain * self.count
        self.high = self.count >= self.threshold
        return True
