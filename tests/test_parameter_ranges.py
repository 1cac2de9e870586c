"""Physical ranges of the parameters (issue 23: mass, temperatures in kelvin, resistance and
remanence coefficients, positions within the stator), declared once in models/interface.py
(RANGES): refused at initialisation with the range in the message, in both flavours with the
same text, and written as min/max in both flavours' modelDescription.xml.

Exact comparisons: messages are one format of the same numbers (repr, and the C repr_double
that writes what repr writes), and the XML attributes one formatting of the declared bounds."""

from __future__ import annotations

import pytest
from fmpy import read_model_description

from maglev import thermal
from models.interface import INTERFACES, RANGES, TEMPERATURE, range_error


def test_every_range_is_used_and_holds_its_default():
    used = set()
    for iface in INTERFACES.values():
        for v in iface.variables:
            if v.min is not None:
                used.add(v.name)
                assert v.type == "Real" and v.causality == "parameter"
                assert v.min <= v.start <= v.max, (iface.name, v.name)
    assert used == set(RANGES)


def test_the_coefficient_ranges_keep_resistance_and_force_constant_positive():
    """R(T) = R (1 + alpha_R (T - 293.15 K)) > 0 and K_f = K_f0 (1 + beta_Kf dT) of the same
    sign at every temperature of the range, with the coefficients at their range's ends."""
    lo, hi = TEMPERATURE
    for a in RANGES["alpha_R"]:
        for T in TEMPERATURE:
            assert 1 + a * (T - thermal.T_REF) > 0
    for b in RANGES["beta_Kf"]:
        assert 1 + b * (hi - lo) > 0 and 1 - b * (hi - lo) > 0


def test_range_error_names_parameter_value_and_range():
    iface = INTERFACES["ObserverController"]
    values = {v.name: v.start for v in iface.variables if v.min is not None}
    assert range_error(iface, values) is None
    values["m"] = 1e300
    assert range_error(iface, values) == ("parameter m = 1e+300 is outside its range "
                                          "[0.001, 1000.0] kg")


CASES = [   # the examples of issue 23 item 7, and one per kind of range
    ("ObserverController", {"m": 1e300},
     "ObserverController: parameter m = 1e+300 is outside its range [0.001, 1000.0] kg"),
    ("ObserverController", {"x_hat": 1e300},
     "ObserverController: parameter x_hat = 1e+300 is outside its range [-1.0, 1.0] m"),
    ("MaglevPlanarMotor", {"T_magnet0": -500.0},
     "MaglevPlanarMotor: parameter T_magnet0 = -500.0 is outside its range [200.0, 500.0] K"),
    ("MaglevPlanarMotor", {"alpha_R": -1.0, "T_coil0": 300.0},
     "MaglevPlanarMotor: parameter alpha_R = -1.0 is outside its range [0.0, 0.01] 1/K"),
    ("MaglevPlanarMotor", {"beta_Kf": 0.01},
     "MaglevPlanarMotor: parameter beta_Kf = 0.01 is outside its range [-0.003, 0.0] 1/K"),
    ("MaglevPlanarMotor", {"x0": 2.5},
     "MaglevPlanarMotor: parameter x0 = 2.5 is outside its range [-1.0, 1.0] m"),
    ("PowerEstimator", {"R_hat": 1e4},
     "PowerEstimator: parameter R_hat = 10000.0 is outside its range [0.001, 1000.0] Ohm"),
    ("FalseGapController", {"x_hat": 3.0},
     "FalseGapController: parameter x_hat = 3.0 is outside its range [-1.0, 1.0] m"),
    ("DesiredGapController", {"y_hat": -1.5},
     "DesiredGapController: parameter y_hat = -1.5 is outside its range [-1.0, 1.0] m"),
]


@pytest.mark.parametrize("name, values, text", CASES)
def test_both_flavours_refuse_out_of_range_values_alike(python_fmus, native_fmus, name, values,
                                                        text):
    from helpers import Host

    got = {}
    for flavour, fmus in (("python", python_fmus), ("native", native_fmus)):
        h = Host(fmus[name], flavour)
        with pytest.raises(Exception, match=r"status 3 \(error\)"):
            h.init(**values)
        errors = [m for s, m in h.messages if s == 3]
        assert errors, h.messages
        got[flavour] = errors[0]
        h.fmu.freeInstance()
    assert got["native"] == text
    assert got["python"].startswith(text)      # pythonfmu adds " (Python ValueError in ...)"


@pytest.mark.parametrize("flavour", ["python", "native"])
def test_model_descriptions_carry_the_ranges(request, flavour):
    fmus = request.getfixturevalue(f"{flavour}_fmus")
    for name, iface in INTERFACES.items():
        md = {v.name: v for v in read_model_description(str(fmus[name])).modelVariables}
        for v in iface.variables:
            got = (md[v.name].min, md[v.name].max)
            want = (None, None) if v.min is None else (repr(v.min), repr(v.max))
            if v.min is not None:
                got = tuple(repr(float(x)) for x in got)
            assert got == want, (name, v.name)
