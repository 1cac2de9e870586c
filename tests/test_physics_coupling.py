"""The coupling between coils of different units (issue 28 item 1, option M_units):
electrics.unit_coupling against a second Neumann discretisation, its C mirror, the plant's
current loop and voltages with the 12 x 12 matrix, both flavours, and the energy balance.

Tolerances: the second discretisation (scrambled Sobol points over each bundle's section
instead of the 6 x 5 cell centres) within 1 % (the issue's bound; the two differ by the
midpoint rule's O(cell^2 / distance^2)); the C flavour bit for bit (the same libm calls in the
same order); plant runs of the two flavours within STATE_ULPS relative (tests/tolerances.py);
the energy balance to 1e-12 of the supply energy (the trapezoidal rule makes it exact up to
the rounding of ~1e5 sums)."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from helpers import ptr, pvec

from maglev.commutation import coil_currents
from maglev.dynamics import Body
from maglev.electrics import (
    MU0,
    coil_loops,
    loops_mutual,
    loops_pair_sum,
    parallel_mutual,
    unit_coupling,
)
from maglev.params import PAPER
from maglev.plant import Plant

NAMES = [f"{u}{j}" for u in "ABCD" for j in (1, 2, 3)]
GEOMETRY_L = dict(inductance=0.0014998, M_adjacent=-0.00028141, M_outer=-0.0000379)


def sobol_loops(p, coil, n, seed):
    """The coil's filament loops at n scrambled Sobol points of its bundle's section."""
    from scipy.stats import qmc

    pts = qmc.Sobol(2, scramble=True, seed=seed).random(n)
    d = -p.c_bundle / 2 + pts[:, 0] * p.c_bundle
    z = pts[:, 1] * p.h_coil
    (cx, cy, _, _, _), = coil_loops(p, 1, 1)[coil][:1]
    along_y = coil // 3 in (0, 2)
    a, b = p.side_spacing / 2 + d, p.L_side / 2 + d
    hx, hy = (a, b) if along_y else (b, a)
    return cx, cy, hx, hy, z


def sobol_mutual(p, j, k, n=256):
    """Neumann's integral averaged over n x n Sobol loop pairs (numpy closed forms)."""
    cxp, cyp, hxp, hyp, zp = sobol_loops(p, j, n, 1 + j)
    cxq, cyq, hxq, hyq, zq = sobol_loops(p, k, n, 101 + k)
    P, Q = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    dz = zp[P] - zq[Q]
    total = 0.0
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            dx = (cxp + s1 * hxp[P]) - (cxq + s2 * hxq[Q])
            total += s1 * s2 * parallel_mutual(cyp - hyp[P], cyp + hyp[P], cyq - hyq[Q],
                                               cyq + hyq[Q], np.sqrt(dx * dx + dz * dz)).sum()
            dy = (cyp + s1 * hyp[P]) - (cyq + s2 * hyq[Q])
            total += s1 * s2 * parallel_mutual(cxp - hxp[P], cxp + hxp[P], cxq - hxq[Q],
                                               cxq + hxq[Q], np.sqrt(dy * dy + dz * dz)).sum()
    return total * (p.n_turns / n) ** 2


def test_the_coupling_agrees_with_a_second_discretisation_and_the_issue():
    M = np.array(unit_coupling(PAPER))
    assert np.all(np.diag(M) == 0) and np.array_equal(M, M.T)
    for u in range(4):
        assert np.all(M[3 * u:3 * u + 3, 3 * u:3 * u + 3] == 0)     # within a unit: parameters
    worst = 0.0
    for j in range(12):
        for k in range(j + 1, 12):
            if j // 3 != k // 3:
                ref = sobol_mutual(PAPER, j, k)
                worst = max(worst, abs(M[j, k] - ref) / abs(ref))
    assert worst < 0.01, worst
    # the issue's quasi-Monte Carlo figures (uH, rounded to its 0.1 uH)
    got = {f"{NAMES[j]}-{NAMES[k]}": round(M[j, k] * 1e6, 1)
           for j, k in ((2, 5), (1, 4), (2, 3), (1, 7))}
    assert got == {"A3-B3": -24.3, "A2-B2": -5.2, "A3-B1": -4.6, "A2-C2": -2.4}


def test_the_loop_formula_reproduces_a_units_outer_mutual():
    """The general loop pair sum on two coils of one unit (cells 12 x 10) against
    loops_mutual's translated-coil form: the same Neumann sum written twice. The four-term
    sums cancel by ~1e6 (terms ~0.5 m, results ~1e-7 m): rounding shows at ~1e-7."""
    loops = coil_loops(PAPER, 12, 10)
    m13 = MU0 / (4 * math.pi) * loops_pair_sum(loops[0], loops[2]) * (PAPER.n_turns / 120) ** 2
    ref = loops_mutual(PAPER, 2 * 4 * PAPER.tau / 3)
    assert abs(m13 - ref) <= 1e-5 * abs(ref)


def test_c_coupling_equals_python(physics_lib):
    out = np.zeros(144)
    physics_lib.t_unit_coupling(ptr(pvec()), ctypes.c_int(6), ctypes.c_int(5), ptr(out))
    assert out.reshape(12, 12).tolist() == [list(r) for r in unit_coupling(PAPER)]


def lift_currents(factor=1.05):
    return coil_currents(factor * PAPER.m * PAPER.g, 0.0, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                         PAPER.K3)


def test_energy_balance_with_the_coupling_on():
    """Current loop, 30 ms of takeoff: supply = Joule + mechanical + magnetic (1/2 i'Lm i with
    the full matrix); and the coupling changes the B and D currents (the lift currents of A
    and C induce into them)."""
    body = Body.from_params(PAPER)
    runs = {}
    for on in (False, True):
        p = Plant(PAPER, body, np.zeros(6), amplifier="current_loop", M_units=on, **GEOMETRY_L)
        i = lift_currents()
        for _ in range(3000):
            p.step(i, 1e-5)
        E = p.energy
        assert abs(E[0] - E[1] - E[2] - p.loop.magnetic_energy()) <= 1e-12 * E[0]
        runs[on] = p.i.copy()
    assert not np.array_equal(runs[True][3:6], runs[False][3:6])


@pytest.mark.parametrize("amplifier", ["ideal", "current_loop"])
def test_both_plant_fmus_agree_with_the_coupling_on(python_fmus, native_fmus, amplifier):
    from helpers import Host
    from tolerances import STATE_ULPS

    values = {"amplifier": amplifier, "M_units": True, "amp_err": 0.0,
              "L_coil": GEOMETRY_L["inductance"], "M_adjacent": GEOMETRY_L["M_adjacent"],
              "M_outer": GEOMETRY_L["M_outer"]}
    i = lift_currents()
    outs = {}
    for flavour, fmus in (("python", python_fmus), ("native", native_fmus)):
        h = Host(fmus["MaglevPlanarMotor"], flavour)
        h.init(**values, **{f"i_{n}": float(v) for n, v in zip(NAMES, i, strict=True)})
        rows = []
        for k in range(200):
            if k == 100:     # a current change: the inductive terms of u
                h.fmu.setReal([h.vr[f"i_{n}"].valueReference for n in NAMES],
                              (0.5 * i).tolist())
            h.run(1)
            rows.append([h.get(n) for n in ["z", "vz"] + [f"u_{n}" for n in NAMES]
                         + [f"i_meas_{n}" for n in NAMES]])
        outs[flavour] = np.array(rows)
        if flavour == "native":
            h.fmu.freeInstance()
    py, c = outs["python"], outs["native"]
    scale = np.abs(py).max(axis=0) + 1e-300
    assert np.all(np.abs(c - py) <= STATE_ULPS * np.finfo(float).eps * scale)


@pytest.mark.parametrize("flavour", ["python", "native"])
def test_the_coupling_needs_a_coil_inductance(request, flavour):
    from helpers import Host

    h = Host(request.getfixturevalue(f"{flavour}_fmus")["MaglevPlanarMotor"], flavour)
    with pytest.raises(Exception, match=r"status 3 \(error\)"):
        h.init(M_units=True)
    assert any("parameter M_units = true needs L_coil > 0" in m for s, m in h.messages
               if s == 3), h.messages
    h.fmu.freeInstance()
