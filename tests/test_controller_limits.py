"""Every controller limits its command to +-i_max per coil (issue 28 item 4, maglev.limits and
models/native/src/limits.c) and says so in its `saturated` output; both flavours alike.

Exact comparisons: the limit is one division and one product per value, written in the same
order in both flavours, and the controllers' currents are equal bit for bit before it
(tests/test_native_fmus.py), so equality is by design."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from helpers import arr, ptr

from maglev.controller import HOVERING, LANDED, RISING, Commutation, DesiredGapLogic, FalseGapLogic
from maglev.limits import I_MAX, U_MAX, limit_command
from maglev.observer import ObserverLogic, ObserverSettings
from maglev.params import PAPER, PAPER_SCENARIO
from maglev.plant import LoopOptions

COM = Commutation(PAPER.tau, PAPER.K_f0, PAPER.K2, PAPER.K3, 0.0, 0.0)
F_MAX = 3 * abs(PAPER.K_f0) * I_MAX      # the lift of the limited currents at z_hat = 0


def test_the_default_limit_is_the_amplifiers():
    assert U_MAX == LoopOptions().U_max and I_MAX == U_MAX / PAPER.R
    assert I_MAX == pytest.approx(18.1132, rel=1e-5)


def test_limit_command_scales_the_command_as_a_whole():
    i = [1.0, -2.0, 0.5] + [0.0] * 9
    same = limit_command(i, 10.0, 2.0)
    assert same[0] is i and same[1:] == (10.0, False)
    lim, F, sat = limit_command(i, 10.0, 1.0)
    assert sat and lim[:3] == [0.5, -1.0, 0.25] and F == 5.0
    assert limit_command([math.nan] + [1.0] * 11, 3.0, 1.0) == ([0.0] * 12, 0.0, True)


def test_c_limit_equals_python(physics_lib):
    rng = np.random.default_rng(28)
    for k in range(200):
        i = rng.normal(0, 10 ** rng.uniform(-1, 8), 12)
        if k % 10 == 0:
            i[rng.integers(12)] = (math.nan, math.inf, -math.inf)[k % 3]
        F = float(rng.normal(0, 1e3))
        i_max = float(10 ** rng.uniform(-1, 2))
        py_i, py_F, py_sat = limit_command(i.tolist(), F, i_max)
        c_i, c_F = arr(i.copy()), ctypes.c_double(F)
        sat = physics_lib.t_limit_command(ptr(c_i), ctypes.byref(c_F), ctypes.c_double(i_max))
        assert (bool(sat), c_F.value, c_i.tolist()) == (py_sat, py_F, list(py_i))


def test_the_paper_strategies_stay_below_the_limit():
    """The paper's default commands: 3.6 A at most, a fifth of the limit; nothing saturates."""
    s = PAPER_SCENARIO
    for logic in (FalseGapLogic(s.z_ce, s.P_zmin, s.dT_frac, PAPER.m, PAPER.g, COM),
                  DesiredGapLogic(s.z_ce, PAPER.m, PAPER.g, COM)):
        for mode in logic._i:
            logic.mode = mode
            assert not logic.saturated()
            assert np.max(np.abs(logic.currents())) < I_MAX / 4


def test_a_weak_force_constant_saturates_the_false_gap_strategy():
    """K_f0 = -0.05 N/A (1/94 of the motor's): 336 A asked, scaled to 18.1 A; F_z_cmd is
    what the limited currents give at the assumed height."""
    s = PAPER_SCENARIO
    com = COM._replace(K_f0=-0.05)
    lg = FalseGapLogic(s.z_ce, s.P_zmin, s.dT_frac, PAPER.m, PAPER.g, com)
    for mode, z_hat in ((RISING, lg.plan.z_cf), (HOVERING, s.z_ce)):
        lg.mode = mode
        full = com.currents(PAPER.m * PAPER.g, z_hat)
        scale = I_MAX / np.max(np.abs(full))
        assert lg.saturated() and np.max(np.abs(lg.currents())) == pytest.approx(I_MAX,
                                                                                rel=1e-15)
        assert lg.force_command() == PAPER.m * PAPER.g * scale
    lg.mode = LANDED
    assert not lg.saturated() and lg.force_command() == 0.0


def diverging_run(logic_or_host, steps=2000, U=1e5):
    """The observer fed a search-coil voltage that no motion gives (U on B2 and D2 from the
    200th sample): its height estimate runs away below the stator and its PID asks ever more
    lift. Returns the largest |F_z_cmd|, the largest |i|, and saturated at the end."""
    worst_F = worst_i = 0.0
    u, i = [0.0] * 12, [0.0] * 12
    lg = logic_or_host
    for k in range(steps):
        if k == 200:
            u[4] = u[10] = U
        lg.update(k * 1e-5, u, i, True, 1e-5)
        i = list(lg.currents())
        worst_F = max(worst_F, abs(lg.force_command()))
        worst_i = max(worst_i, max(abs(x) for x in i))
    return worst_F, worst_i, lg.saturated


def test_a_diverging_estimate_saturates_rather_than_commanding_meganewtons():
    base = ObserverSettings(identify=False, meas_err=0.0)
    unlimited = diverging_run(ObserverLogic(base._replace(i_max=1e300)))
    assert unlimited[0] > 1e6                      # what the observer asks for: 1.7 MN
    F, i, sat = diverging_run(ObserverLogic(base))
    assert sat and i == pytest.approx(I_MAX, rel=1e-15) and F <= F_MAX * (1 + 1e-15)


@pytest.mark.parametrize("name, values", [
    ("FalseGapController", {"K_f0": -0.05}),
    ("DesiredGapController", {"K_f0": -0.05}),
])
def test_both_controller_fmus_report_saturation(python_fmus, native_fmus, name, values):
    from helpers import Host

    outs = {}
    for flavour, fmus in (("python", python_fmus), ("native", native_fmus)):
        h = Host(fmus[name], flavour)
        h.init(levitate=True, **values)
        rows = []
        for _ in range(3):
            h.run(1)
            rows.append([h.get("F_z_cmd"), *(h.get(f"i_{u}{j}") for u in "ABCD"
                                              for j in (1, 2, 3)),
                         h.fmu.getBoolean([h.vr["saturated"].valueReference])[0]])
        outs[flavour] = rows
        if flavour == "native":
            h.fmu.freeInstance()
    assert outs["python"] == outs["native"]
    last = outs["native"][-1]
    assert last[-1] and max(abs(x) for x in last[1:13]) == pytest.approx(I_MAX, rel=1e-15)


class FmuLogic:
    """The ObserverController FMU driven like ObserverLogic (diverging_run)."""

    def __init__(self, host):
        self.h = host
        self.names = [f"{u}{j}" for u in "ABCD" for j in (1, 2, 3)]

    def update(self, t, u, i, levitate, h):
        f = self.h.fmu
        f.setReal([self.h.vr[f"u_{n}"].valueReference for n in self.names], u)
        f.setReal([self.h.vr[f"i_meas_{n}"].valueReference for n in self.names], i)
        f.setBoolean([self.h.vr["levitate"].valueReference], [levitate])
        self.h.run(1, h)

    def currents(self):
        return [self.h.get(f"i_{n}") for n in self.names]

    def force_command(self):
        return self.h.get("F_z_cmd")

    @property
    def saturated(self):
        return self.h.fmu.getBoolean([self.h.vr["saturated"].valueReference])[0]


def test_both_observer_fmus_saturate_a_diverging_estimate(python_fmus, native_fmus):
    from helpers import Host

    got = {}
    for flavour, fmus in (("python", python_fmus), ("native", native_fmus)):
        h = Host(fmus["ObserverController"], flavour)
        h.init(identify=False, meas_err=0.0)
        got[flavour] = diverging_run(FmuLogic(h), steps=600)
        if flavour == "native":
            h.fmu.freeInstance()
    assert got["python"] == got["native"]
    F, i, sat = got["native"]
    assert sat and i == pytest.approx(I_MAX, rel=1e-15) and F <= F_MAX * (1 + 1e-15)
