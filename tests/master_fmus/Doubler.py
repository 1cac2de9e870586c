"""Same ports as Gain, but y = 2 * k * u (for --fmu swap tests).
ny = 2 * n, flag = not b, where u, n, b are the inputs seen during that step.
Outputs keep their start values (y = 0, ny = 0, flag = False) until the first step.
"""

from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class RealU(Real):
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


class Doubler(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 1.0
        self.u = 0.0
        self.v = 0.0
        self.w = 0.0
        self.n = 0
        self.b = False
        self.enable = True
        self.y = 0.0
        self.ny = 0
        self.flag = False
        self.internal = 0.0
        I, O = Fmi2Causality.input, Fmi2Causality.output
        D = Fmi2Variability.discrete
        self.register_variable(
            Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(RealU("u", unit="m", causality=I))
        self.register_variable(RealU("v", unit="V", causality=I))
        self.register_variable(Real("w", causality=I))
        self.register_variable(Integer("n", causality=I, variability=D))
        self.register_variable(Boolean("b", causality=I, variability=D))
        self.register_variable(Boolean("enable", causality=I, variability=D))
        self.register_variable(RealU("y", unit="m", causality=O))
        self.register_variable(Integer("ny", causality=O, variability=D))
        self.register_variable(Boolean("flag", causality=O, variability=D))
        self.register_variable(Real("internal", causality=Fmi2Causality.local))


    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        return _add_unit_definitions(root, self.vars.values())
    def do_step(self, current_time, step_size):
        self.y = 2.0 * self.k * self.u if self.enable else 0.0
        self.ny = 2 * self.n
        self.flag = not self.b
        self.internal = self.v + self.w
        return True
