"""The FMI 3.0 co-simulation test FMUs of tests/fmi3_fmus/ (C, built by the session fixture
fmi3_test_fmus): standard-clean for fmpy, the physics they promise under fmpy.simulate_fmu
(bouncing ball against the closed-form impact sequence, Van der Pol against scipy, every
FMI 3 type fed through at its extremes, termination at the requested time), and the glue's
refusals."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmi3_fmus.fmi3_build import MODELS, TYPES
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from tolerances import EPS, assert_close_rel, column_scale

NAMES = list(MODELS)


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validate_finds_no_problem(fmi3_test_fmus, name):
    assert validate_fmu(str(fmi3_test_fmus[name])) == []


@pytest.mark.parametrize("name", NAMES)
def test_model_description(fmi3_test_fmus, name):
    md = read_model_description(str(fmi3_test_fmus[name]))
    assert md.fmiVersion == "3.0" and md.modelExchange is None
    assert md.coSimulation.modelIdentifier == name and not md.coSimulation.hasEventMode
    assert float(md.defaultExperiment.stopTime) == MODELS[name].experiment["stopTime"]
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type.startswith("Float"):
            assert v.unit, v.name
    names = set(zipfile.ZipFile(fmi3_test_fmus[name]).namelist())
    assert {f"binaries/x86_64-linux/{name}.so", f"sources/{name}.c", "sources/fmi3_glue.c",
            "sources/model.h", "sources/model_vars.h"} <= names


# ---- BouncingBall -------------------------------------------------------------------------
H0, G, E, V_MIN = 1.0, 9.81, 0.7, 0.1


def ball_impacts(h0=H0, g=G, e=E, v_min=V_MIN):
    """Closed form: the impact times and the speeds the ball leaves the floor with (0 at the
    last impact, after which it rests)."""
    t = math.sqrt(2 * h0 / g)
    v = g * t
    times, leave = [], []
    while True:
        times.append(t)
        v *= e
        if v < v_min:
            leave.append(0.0)
            return np.array(times), np.array(leave)
        leave.append(v)
        t += 2 * v / g


def ball_state(t, h0=H0, g=G, e=E, v_min=V_MIN):
    """Closed-form h(t), v(t) between the impacts."""
    times, leave = ball_impacts(h0, g, e, v_min)
    k = np.searchsorted(times, t, side="right")  # impacts at or before t
    if k == 0:
        return h0 - 0.5 * g * t * t, -g * t
    tau = t - times[k - 1]
    v0 = leave[k - 1]
    if v0 == 0.0:
        return 0.0, 0.0
    return v0 * tau - 0.5 * g * tau * tau, v0 - g * tau


def test_bouncing_ball_impacts_and_apexes(fmi3_test_fmus):
    dt = 1e-3
    r = simulate_fmu(str(fmi3_test_fmus["BouncingBall"]), output_interval=dt, stop_time=3.0)
    t, h, v, n = r["time"], r["h"], r["v"], r["bounces"]
    times, leave = ball_impacts()
    assert n[-1] == len(times) == 11  # e^k sqrt(2 g h0) < v_min = 0.1 m/s first at k = 11
    assert h.min() >= 0.0 and h[-1] == 0.0 and v[-1] == 0.0

    # Impact times from the samples: between the samples before and after an impact the flow
    # is exact (constant g), so the impact lies at the root of h + v tau - g tau^2 / 2 from
    # the sample before it. The FMU cuts its step at the impact by bisection to 1e-15 (1 + tau)
    # s; with rounding of h and v (1e-16 m, m/s) the reconstructed time is good to ~1e-14 s,
    # so 1e-12 s is a tolerance that still catches a step not cut at the impact (~dt).
    jumps = np.flatnonzero(np.diff(n) == 1)
    assert len(jumps) == len(times)  # dt = 1 ms < the shortest flight (25 ms): one per sample
    found = []
    for i in jumps:
        tau = (v[i] + math.sqrt(v[i] ** 2 + 2 * G * h[i])) / G
        found.append(t[i] + tau)
    assert found[0] == pytest.approx(math.sqrt(2 * H0 / G), abs=1e-12)
    np.testing.assert_allclose(found, times, rtol=0, atol=1e-12)

    # Apexes: in each flight the energy height h + v^2 / (2 g) is the apex (exact flow), and
    # successive apexes fall by e^2 (rebound speed e v). The FMU advances h, v by the exact
    # flow each step, rounded: <= 1 ulp of H0 per step over a flight (<= 2 e sqrt(2 H0 / g)
    # / dt steps, 13 ulp seen); 1e-12 relative for the apexes is far below the e^2 ratio's
    # error a wrong reset would give.
    apex = []
    for k in range(1, len(times)):
        flight = (n == k) & (t > times[k - 1]) & (t < times[k])
        e_h = h[flight] + v[flight] ** 2 / (2 * G)
        steps = 2 * E * math.sqrt(2 * H0 / G) / dt
        assert_close_rel(e_h, np.full(len(e_h), e_h.mean()), steps, H0, "energy height")
        apex.append(e_h.mean())
        # the highest sample lies within dt / 2 of the apex: at most g dt^2 / 8 lower
        assert 0 <= e_h.mean() - h[flight].max() <= G * dt * dt / 8 + steps * EPS * H0
    apex = np.array(apex)
    assert apex[0] == pytest.approx(H0 * E * E, rel=1e-12)
    np.testing.assert_allclose(apex[1:] / apex[:-1], E * E, rtol=1e-12)


@pytest.mark.parametrize("dt", [0.25, 0.01, 0.0123])
def test_bouncing_ball_any_step_is_the_closed_form(fmi3_test_fmus, dt):
    """Several impacts inside one doStep (0.25 s), one per step or none (10 ms, 12.3 ms):
    every sample is the closed-form state. Tolerance: the impact times are found to ~1e-14 s
    (bisection), a time error delta moves h by |v| delta < 5e-14 m and v by g delta; the sum
    of the flows and resets over 11 impacts rounds to a few 1e-15. 1e-11 m, m/s is far
    below a missed or late impact (g dt^2 ~ 6e-4 m for dt = 10 ms)."""
    r = simulate_fmu(str(fmi3_test_fmus["BouncingBall"]), output_interval=dt, stop_time=3.0)
    ref = np.array([ball_state(t) for t in r["time"]])
    np.testing.assert_allclose(r["h"], ref[:, 0], rtol=0, atol=1e-11)
    np.testing.assert_allclose(r["v"], ref[:, 1], rtol=0, atol=1e-11)


def test_bouncing_ball_parameters(fmi3_test_fmus):
    h0, g, e = 2.0, 1.62, 0.5  # the Moon, a softer ball
    r = simulate_fmu(str(fmi3_test_fmus["BouncingBall"]), output_interval=0.01, stop_time=10,
                     start_values={"h": h0, "g": g, "e": e})
    ref = np.array([ball_state(t, h0, g, e) for t in r["time"]])
    np.testing.assert_allclose(r["h"], ref[:, 0], rtol=0, atol=1e-11)
    assert r["bounces"][-1] == len(ball_impacts(h0, g, e)[0])


# ---- VanDerPol ----------------------------------------------------------------------------
def _van_der_pol_errors(fmu, h_max, mu=1.0):
    from scipy.integrate import solve_ivp

    r = simulate_fmu(str(fmu), output_interval=0.01, start_values={"h_max": h_max, "mu": mu})

    def f(_t, x):
        return [x[1], mu * (1 - x[0] ** 2) * x[1] - x[0]]

    ref = solve_ivp(f, (0, 20), [2.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-13,
                    t_eval=r["time"])
    assert ref.success
    return max(np.abs(r["x0"] - ref.y[0]).max(), np.abs(r["x1"] - ref.y[1]).max())


@pytest.mark.parametrize("mu, bound", [(1.0, 3e-11), (3.0, 3e-9)])
def test_van_der_pol_against_solve_ivp(fmi3_test_fmus, mu, bound):
    """RK4 with 1 ms substeps over 20 s (3 limit cycles of mu = 1; relaxation oscillations at
    mu = 3) against DOP853 at rtol = atol = 1e-13, every 10 ms, x0 and x1. Observed 1.1e-11
    (mu = 1) and 1.1e-9 (mu = 3); the bounds are 3 times that: the global RK4 error C h^4
    plus the reference's own error (DOP853 at 1e-12 and at 1e-13 differ by 1e-11). That
    the difference is the RK4 truncation error and not a wrong equation shows in its order:
    doubling h_max raises it 2^4 = 16 times (observed 16.1 and 15.9)."""
    fmu = fmi3_test_fmus["VanDerPol"]
    err = _van_der_pol_errors(fmu, 1e-3, mu)
    err2 = _van_der_pol_errors(fmu, 2e-3, mu)
    assert err < bound
    assert 14 < err2 / err < 18


# ---- Feedthrough --------------------------------------------------------------------------
NUMERIC = [t for t in TYPES if t not in ("Boolean", "String", "Binary")]


def _extremes(t: str, which: int):
    if t.startswith("Float"):
        fi = np.finfo(np.float32 if t == "Float32" else np.float64)
        return [float(fi.min), float(fi.max), float(fi.smallest_subnormal), -0.0][which]
    ii = np.iinfo(np.dtype(t.lower()))
    return [int(ii.min), int(ii.max), 0, -1 if ii.min < 0 else 1][which]


STRINGS = ["", "ünïcödé ✓ and a\ttab", "x" * 10000, "none"]
BINARIES = [bytes(range(256)), b"", b"\x00" * 7, b"\xff"]


@pytest.mark.parametrize("which", [0, 1, 2, 3])
def test_feedthrough_every_type_extremes(fmi3_test_fmus, which):
    """Inputs and parameters of every type at an extreme (lowest, highest, smallest float /
    zero, -0.0 / -1): each output equals its input bit for bit at every sample, each
    parameter reads back as set. Strings and binaries (fmpy's recorder keeps neither) are
    read from the instance at every step."""
    starts = {}
    for t in NUMERIC:
        starts[f"{t}_input"] = _extremes(t, which)
        starts[f"{t}_parameter"] = _extremes(t, (which + 1) % 4)
    starts["Boolean_input"] = which % 2 == 0
    starts["Boolean_parameter"] = which % 2 == 1
    starts["String_input"] = STRINGS[which]
    starts["String_parameter"] = STRINGS[(which + 1) % 4]
    starts["Binary_input"] = BINARIES[which].hex()
    starts["Binary_parameter"] = BINARIES[(which + 1) % 4].hex()
    md = read_model_description(str(fmi3_test_fmus["Feedthrough"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    seen = []

    def step_finished(time, recorder):
        fmu = recorder.fmu
        s_out, s_par = fmu.getString([vr["String_output"], vr["String_parameter"]])
        b_out, b_par = fmu.getBinary([vr["Binary_output"], vr["Binary_parameter"]])
        seen.append((time, s_out, s_par, bytes(b_out), bytes(b_par)))
        return True

    names = [f"{t}_{k}" for t in NUMERIC + ["Boolean"] for k in ("input", "output",
                                                                   "parameter")]
    r = simulate_fmu(str(fmi3_test_fmus["Feedthrough"]), start_values=starts, output=names,
                     output_interval=0.1, step_finished=step_finished)
    assert len(r) == 11 and len(seen) == 10
    for t in NUMERIC + ["Boolean"]:
        out, inp = r[f"{t}_output"], r[f"{t}_input"]
        assert out.dtype == np.dtype(np.bool_ if t == "Boolean" else t.lower()), t
        same_bits = np.ascontiguousarray(out).tobytes() == np.ascontiguousarray(inp).tobytes()
        assert same_bits, t  # bit for bit (also -0.0)
        assert np.all(inp == starts[f"{t}_input"]), t
        assert np.all(r[f"{t}_parameter"] == starts[f"{t}_parameter"]), t
        if t.startswith("Float"):
            assert np.all(np.signbit(out) == np.signbit(np.float64(starts[f"{t}_input"])))
    for _, s_out, s_par, b_out, b_par in seen:
        assert (s_out, s_par) == (STRINGS[which], STRINGS[(which + 1) % 4])
        assert (b_out, b_par) == (BINARIES[which], BINARIES[(which + 1) % 4])


def _instantiate(fmu_path, tmp_path, name="inst", early_return=False):
    md = read_model_description(str(fmu_path))
    unzip = tmp_path / md.coSimulation.modelIdentifier
    zipfile.ZipFile(fmu_path).extractall(unzip)
    messages = []

    def logger(env, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(unzip),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate(logMessage=logger, earlyReturnAllowed=early_return)
    return fmu, md, {v.name: v.valueReference for v in md.modelVariables}, messages


def test_feedthrough_direct_and_refusals(fmi3_test_fmus, tmp_path):
    """In step mode an input set shows on the output at once (direct feedthrough, declared
    in ModelStructure); the glue refuses what the standard forbids, with a message."""
    fmu, md, vr, log = _instantiate(fmi3_test_fmus["Feedthrough"], tmp_path)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.setInt64([vr["Int64_input"]], [-(2**63)])
    fmu.setUInt64([vr["UInt64_input"]], [2**64 - 1])
    fmu.setString([vr["String_input"]], ["changed"])
    fmu.setBinary([vr["Binary_input"]], [b"\x01\x00\x02"])
    assert fmu.getInt64([vr["Int64_output"]]) == [-(2**63)]
    assert fmu.getUInt64([vr["UInt64_output"]]) == [2**64 - 1]
    assert fmu.getString([vr["String_output"]]) == ["changed"]
    assert bytes(fmu.getBinary([vr["Binary_output"]])[0]) == b"\x01\x00\x02"
    outs = [o.variable.name for o in md.outputs]
    assert {o.variable.name: [d.name for d in o.dependencies] for o in md.outputs} == {
        n: [n.replace("output", "input")] for n in outs}

    refused = [
        (lambda: fmu.setInt32([vr["Int32_parameter"]], [1]), "fixed parameter"),
        (lambda: fmu.setInt32([vr["Int32_output"]], [1]), "cannot be set"),
        (lambda: fmu.setFloat64([0], [1.0]), "time (value reference 0) cannot be set"),
        (lambda: fmu.getInt32([vr["UInt32_output"]]), "is a UInt32"),
        (lambda: fmu.getFloat64([999]), "unknown value reference 999"),
        (lambda: fmu.doStep(0.5, 0.1), "not where the FMU is"),
        (lambda: fmu.doStep(0.0, 0.0), "not positive"),
        (lambda: fmu.getFMUState(), "canGetAndSetFMUState"),
        (lambda: fmu.enterEventMode(), "no event mode"),
        (lambda: fmu.enterConfigurationMode(), "no structural parameters"),
        (lambda: fmu.getOutputDerivatives([vr["Float64_output"]], [1]),
         "maxOutputDerivativeOrder"),
        (lambda: fmu.getDirectionalDerivative([vr["Float64_output"]],
                                              [vr["Float64_input"]], [1.0], 1),
         "providesDirectionalDerivatives"),
    ]
    for call, words in refused:
        n = len(log)
        with pytest.raises(FMICallException):
            call()
        assert len(log) == n + 1 and words in log[-1][2] and log[-1][1] == "logStatusError"
    # a refused set changes nothing (all or nothing)
    with pytest.raises(FMICallException):
        fmu.setInt32([vr["Int32_input"], vr["Int32_output"]], [5, 5])
    assert fmu.getInt32([vr["Int32_input"]]) == [0]
    fmu.doStep(0.0, 0.1)
    fmu.terminate()
    fmu.reset()
    assert fmu.getString([vr["String_input"]]) == [""]
    fmu.freeInstance()


def test_instantiation_refusals(fmi3_test_fmus, tmp_path):
    path = fmi3_test_fmus["VanDerPol"]
    md = read_model_description(str(path))
    unzip = tmp_path / "vdp"
    zipfile.ZipFile(path).extractall(unzip)
    messages = []

    def logger(env, status, category, message):
        messages.append(message.decode())

    for token, event_mode, words in [("{not-this-one}", False, "instantiation token"),
                                     (md.guid, True, "no event mode")]:
        fmu = FMU3Slave(guid=token, unzipDirectory=str(unzip), modelIdentifier="VanDerPol",
                        instanceName="x")
        with pytest.raises(Exception, match="Failed to instantiate FMU"):  # NULL instance
            fmu.instantiate(eventModeUsed=event_mode, logMessage=logger)
        assert words in messages.pop() and not messages


def test_model_errors_refuse_initialization(fmi3_test_fmus, tmp_path):
    fmu, _, vr, log = _instantiate(fmi3_test_fmus["BouncingBall"], tmp_path)
    fmu.setFloat64([vr["v_min"]], [0.0])
    fmu.enterInitializationMode(startTime=0.0)
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert "v_min = 0: must be > 0" in log[-1][2]
    fmu.freeInstance()


# ---- Terminator ---------------------------------------------------------------------------
@pytest.mark.parametrize("t_stop, early, last", [
    (1.0, False, 1.0),    # the default: t_stop on a communication point, stop time 2 s
    (0.35, False, 0.4),   # inside a step, no early return: the step is completed
    (0.35, True, 0.35),   # inside a step, early return allowed: the step ends at t_stop
])
def test_terminator_stops_the_run(fmi3_test_fmus, t_stop, early, last):
    r = simulate_fmu(str(fmi3_test_fmus["Terminator"]), output_interval=0.1,
                     start_values={"t_stop": t_stop}, early_return_allowed=early)
    # <= 20 steps of 0.1 summed (fmpy's grid, the FMU's t + h): <= 1/2 ulp of t per step
    assert_close_rel(r["time"][-1], last, 10, what="time")
    assert_close_rel(r["time_reached"][-1], last, 10, what="time_reached")
    assert r["steps"][-1] == math.ceil(t_stop / 0.1 - 1e-9)
    assert np.all(r["time"] <= last + 10 * EPS * last)        # the same 10 ulp


def test_terminator_refuses_a_step_after_asking(fmi3_test_fmus, tmp_path):
    fmu, _, vr, log = _instantiate(fmi3_test_fmus["Terminator"], tmp_path)
    fmu.setFloat64([vr["t_stop"]], [0.2])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    assert fmu.doStep(0.0, 0.1)[1] is False
    assert fmu.doStep(0.1, 0.1)[1] is True
    with pytest.raises(FMICallException):
        fmu.doStep(0.2, 0.1)
    assert "asked to terminate" in log[-1][2]
    fmu.terminate()
    fmu.freeInstance()


# ---- the same FMUs through the master: `cosim run` ------------------------------------------
ROOT = Path(__file__).resolve().parent.parent
FEED_TYPES = [t for t in TYPES if t not in ("String", "Binary")]  # what cosim connects


def cosim_run(tmp_path, doc, name="scenario"):
    """`cosim run` on doc (written as JSON in tmp_path): (columns -> CSV texts, summary)."""
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(doc, indent=1))
    out = tmp_path / f"{name}_out"
    p = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(path), "-o", str(out)],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    with open(out / doc["outputs"]["file"], newline="") as f:
        rows = list(csv.reader(f))
    cols = {c: [r[j] for r in rows[1:]] for j, c in enumerate(rows[0])}
    return cols, json.loads((out / "summary.json").read_text())


def single(fmu, stop, step, variables, parameters=None):
    return {"format": "1.0", "fmus": {"m": {"path": str(fmu), "parameters": parameters or {}}},
            "connections": [], "experiment": {"start": 0.0, "stop": stop, "step": step},
            "outputs": {"variables": [f"m.{v}" for v in variables], "file": "m.csv"}}


def same_calls(fmu, tmp_path, names, times, steps, start=None):
    """fmi3DoStep(times[k], steps[k]) for every k with fmpy's FMU3Slave: the values of
    `names` (Float64 or Int32) at times[0] and after every step."""
    md = read_model_description(str(fmu))
    unzip = tmp_path / f"calls_{md.coSimulation.modelIdentifier}"
    zipfile.ZipFile(fmu).extractall(unzip)
    var = {v.name: v for v in md.modelVariables}
    s = FMU3Slave(guid=md.guid, unzipDirectory=str(unzip),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="calls")
    s.instantiate()
    for n, value in (start or {}).items():
        s.setFloat64([var[n].valueReference], [value])
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()

    def row():
        return [float((s.getFloat64 if var[n].type == "Float64" else s.getInt32)(
            [var[n].valueReference])[0]) for n in names]

    rows = [row()]
    for t, h in zip(times, steps, strict=True):
        s.doStep(t, h)
        rows.append(row())
    s.terminate()
    s.freeInstance()
    return np.array(rows)


@pytest.mark.parametrize("name, names, stop, step, start", [
    ("BouncingBall", ["h", "v", "bounces"], 3.0, 0.01, {"e": 0.8}),
    ("VanDerPol", ["x0", "x1"], 20.0, 0.01, {"mu": 2.0}),
])
def test_cosim_run_equals_fmpy(fmi3_test_fmus, tmp_path, name, names, stop, step, start):
    """cosim and fmpy.simulate_fmu at the same step: the same grid t_k = k h (bit for bit),
    but cosim hands fmi3DoStep the step h itself and fmpy the difference t_(k+1) - t_k, which
    differs from h in the last bits (e.g. 0.03 - 0.02 = 0.009999999999999998). Making each
    one's calls with fmpy's FMU3Slave gives each one's numbers bit for bit, so that is the
    whole difference; it is bounded by 1e-12: the step sizes differ by an ulp of t (< 4e-15
    for t <= 20 s), fmpy's steps add up to t_k exactly (Sterbenz) and cosim's to k h, so the
    two runs are the same trajectory sampled 1e-15 s apart plus rounding; observed 6e-14 m/s
    (ball, v ~ 5 m/s) and 8e-14 (Van der Pol)."""
    fmu = fmi3_test_fmus[name]
    cols, summary = cosim_run(tmp_path, single(fmu, stop, step, names, start))
    assert summary["status"] == "ok" and summary["ended_by"] is None
    t = np.array([float(x) for x in cols["time"]])
    got = np.array([[float(x) for x in cols[f"m.{n}"]] for n in names]).T
    ref = simulate_fmu(str(fmu), output_interval=step, stop_time=stop, start_values=start)
    assert np.array_equal(t, ref["time"])
    fm = np.array([ref[n] for n in names], dtype=float).T
    # the bound above (1e-12 on magnitudes of 1 to 5) as 4096 ulp of each column's magnitude
    assert_close_rel(got, fm, 4096, column_scale(fm), "cosim vs fmpy")
    n = len(t) - 1
    assert np.array_equal(got, same_calls(fmu, tmp_path, names, t[:-1], [step] * n, start))
    assert np.array_equal(fm, same_calls(fmu, tmp_path, names, t[:-1], np.diff(t), start))
    if name == "BouncingBall":
        assert got[-1, 2] == np.sum(ball_impacts(e=0.8)[0] <= stop) == 6


def _feed_values(which: int) -> dict:
    vals = {f"{t}_input": _extremes(t, which) for t in NUMERIC}
    vals["Float32_input"] = float(np.float32(vals["Float32_input"]))
    vals["Boolean_input"] = which % 2 == 0
    return vals


def _parse(t: str, text: str):
    if t.startswith("Float"):
        return float(text)
    return int(text) if t != "Boolean" else bool(int(text))


@pytest.mark.parametrize("which", [0, 1, 2, 3])
def test_cosim_feedthrough_equals_fmpy(fmi3_test_fmus, tmp_path, which):
    """Inputs given as parameters at an extreme of their type (String too: cosim sets it, it
    cannot record it): cosim's CSV has every output equal to its input, digit for digit
    (repr for floats, exact integers also for Int64 / UInt64), and to fmpy's recording."""
    fmu = fmi3_test_fmus["Feedthrough"]
    vals = _feed_values(which)
    params = {**vals, "String_input": STRINGS[which]}
    outs = [f"{t}_output" for t in FEED_TYPES]
    doc = single(fmu, 1.0, 0.1, outs, params)
    doc["experiment"]["unconnected_inputs"] = "use-start"  # Binary_input: cosim sets none
    cols, _ = cosim_run(tmp_path, doc)
    ref = simulate_fmu(str(fmu), output_interval=0.1, start_values=params, output=outs)
    assert len(cols["time"]) == len(ref) == 11
    for t in FEED_TYPES:
        got = [_parse(t, x) for x in cols[f"m.{t}_output"]]
        want = vals[f"{t}_input"]
        assert all(g == want and type(g) is type(want) for g in got), (t, got[0], want)
        if t.startswith("Float"):
            assert all(math.copysign(1, g) == math.copysign(1, want) for g in got)
        assert [ref[f"{t}_output"][k].item() for k in range(11)] == got, t


def test_cosim_terminator_ends_the_run_where_fmpy_does(fmi3_test_fmus, tmp_path):
    """t_stop = 1 s: the step from 0.9 s asks to terminate with status OK, so it was taken:
    cosim keeps its row (t = 1.0 s) as fmpy does, ends cleanly and says in summary.json who
    ended it, when, and the FMU's lastSuccessfulTime. Both have the same 11 rows."""
    fmu = fmi3_test_fmus["Terminator"]
    cols, summary = cosim_run(tmp_path, single(fmu, 2.0, 0.1, ["time_reached", "steps"]))
    ref = simulate_fmu(str(fmu), output_interval=0.1)
    assert ref["time"][-1] == pytest.approx(1.0) and len(ref) == 11
    assert len(cols["time"]) == 11 and summary["status"] == "ok"
    assert summary["ended_by"] == {
        "instance": "m", "time": float(cols["time"][-1]), "step": 10,
        "last_successful_time": pytest.approx(1.0),
        "reason": "fmi3DoStep returned terminateSimulation = true"}
    # grid times: cosim's t_k = k h, fmpy's sums of steps: equal to an ulp
    assert_close_rel([float(x) for x in cols["time"]], ref["time"], 1, ref["time"], "time")
    # the FMU's own t + h: cosim hands it h, fmpy t_(k+1) - t_k (0.5 + 0.1 = 0.6 for cosim,
    # 0.5 + 0.10000000000000009 = 0.6000000000000001 for fmpy): equal to an ulp
    assert_close_rel([float(x) for x in cols["m.time_reached"]], ref["time_reached"], 1,
                     np.abs(ref["time_reached"]), "time_reached")
    assert [int(x) for x in cols["m.steps"]] == ref["steps"].tolist()


def test_cosim_two_fmi3_fmus_connected_through_every_type(fmi3_test_fmus, tmp_path):
    """a -> b through all eleven connectable FMI 3 types (Gauss-Seidel, a first): b's outputs
    carry a's inputs bit for bit, the lowest values from t = 0 and, after events at 0.5 s that
    set a's inputs to the highest, from the 0.6 s row on (a row of cosim's CSV at t_k holds
    the outputs before the events and the step at t_k). String and Binary connections are
    refused before anything runs, with the reason."""
    fmu = fmi3_test_fmus["Feedthrough"]
    low, high = _feed_values(0), _feed_values(1)
    doc = {"format": "1.0",
           "fmus": {"a": {"path": str(fmu), "parameters": low}, "b": {"path": str(fmu)}},
           "connections": [{"from": f"a.{t}_output", "to": f"b.{t}_input"}
                           for t in FEED_TYPES],
           "experiment": {"start": 0.0, "stop": 1.0, "step": 0.1, "order": ["a", "b"],
                          "unconnected_inputs": "use-start"},
           "events": [{"time": 0.5, "variable": f"a.{t}_input", "value": high[f"{t}_input"]}
                      for t in FEED_TYPES],
           "outputs": {"variables": [f"b.{t}_output" for t in FEED_TYPES], "file": "ab.csv"}}
    cols, _ = cosim_run(tmp_path, doc)
    t = [float(x) for x in cols["time"]]
    assert len(t) == 11
    for ty in FEED_TYPES:
        got = [_parse(ty, x) for x in cols[f"b.{ty}_output"]]
        want = [(high if tk > 0.5 + 1e-9 else low)[f"{ty}_input"] for tk in t]
        assert got == want and all(type(g) is type(w) for g, w in zip(got, want, strict=True)), ty
    for ty in ("String", "Binary"):
        bad = {**doc, "connections": [{"from": f"a.{ty}_output", "to": f"b.{ty}_input"}],
               "events": []}
        path = tmp_path / f"bad_{ty}.json"
        path.write_text(json.dumps(bad))
        p = subprocess.run([sys.executable, "-m", "cosim.cli", "check", "--no-init", str(path)],
                           capture_output=True, text=True, cwd=ROOT)
        assert p.returncode == 2
        assert f"FMI 3 {ty} connections are not supported" in p.stderr


# ---- the binary's exports and the event log ---------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_exports_every_fmi3_function_and_nothing_else(fmi3_test_fmus, tmp_path, name):
    """Every function fmi3FunctionTypes.h declares (the standard's full set, co-simulation or
    not: the others refuse with a message) and no other symbol: the glue is compiled with
    -fvisibility=hidden."""
    import re

    from fmi3_fmus.fmi3_build import headers_dir

    declared = set(re.findall(r"\b(fmi3\w+)TYPE\b",
                              (headers_dir() / "fmi3FunctionTypes.h").read_text()))
    assert len(declared) == 75
    zipfile.ZipFile(fmi3_test_fmus[name]).extract(f"binaries/x86_64-linux/{name}.so", tmp_path)
    p = subprocess.run(["nm", "-D", "--defined-only",
                        str(tmp_path / "binaries" / "x86_64-linux" / f"{name}.so")],
                       capture_output=True, text=True, check=True)
    exported = {line.split()[-1] for line in p.stdout.splitlines()
                if line.split()[1] in ("T", "t")}
    assert exported == declared


def test_bouncing_ball_logs_its_impacts(fmi3_test_fmus, tmp_path):
    """With logging on, the impacts found inside fmi3DoStep are logged (category logEvents)
    with their time; one 1.5 s step holds the first two impacts."""
    fmu, _, vr, log = _instantiate(fmi3_test_fmus["BouncingBall"], tmp_path)
    fmu.setDebugLogging(True, ["logEvents"])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1.5)
    events = [m for _, cat, m in log if cat == "logEvents"]
    times, leave = ball_impacts()
    assert len(events) == 2 == np.sum(times <= 1.5)
    for k, msg in enumerate(events):
        head, tail = msg.split(" at t = ")
        assert head == f"impact {k + 1}"
        t_k, v_k = tail.split(", leaving with v = ")
        # printed with %.17g; the impact located as in test_bouncing_ball_impacts_and_apexes
        # (1e-12 s, g times that for the speed: an event-location tolerance, SI units)
        assert float(t_k) == pytest.approx(times[k], abs=1e-12)
        assert float(v_k.split()[0]) == pytest.approx(leave[k], abs=G * 1e-12)
    assert fmu.getInt32([vr["bounces"]]) == [2]
    fmu.terminate()
    fmu.freeInstance()


ASAN_RUN = r'''
import sys
from fmpy import simulate_fmu
d = sys.argv[1]
simulate_fmu(f"{d}/BouncingBall.fmu", output_interval=0.25, stop_time=3)
simulate_fmu(f"{d}/BouncingBall.fmu", output_interval=0.001, stop_time=3)
simulate_fmu(f"{d}/VanDerPol.fmu", output_interval=0.01)
simulate_fmu(f"{d}/Terminator.fmu", early_return_allowed=True, start_values={"t_stop": 0.35})
vr = {n: i for i, n in enumerate(sys.argv[2:], start=1)}

def change_strings(t, rec):
    f = rec.fmu
    f.getString([vr["String_output"], vr["String_parameter"]])
    f.getBinary([vr["Binary_output"], vr["Binary_parameter"]])
    f.setString([vr["String_input"]], ["x" * (int(t * 100) + 1)])
    f.setBinary([vr["Binary_input"]], [bytes(range(int(t * 10)))])
    return True

simulate_fmu(f"{d}/Feedthrough.fmu", step_finished=change_strings,
             start_values={"String_input": "abc", "Binary_input": "00ff"})
print("clean")
'''


def test_no_memory_errors_under_address_and_undefined_sanitizers(tmp_path):
    """The four FMUs built with -fsanitize=address,undefined, run by fmpy in a process with
    libasan preloaded: every path of the glue that allocates (strings and binaries set,
    copied and freed every step, reset-free runs of each model, an early return) without a
    report (halt_on_error: any finding fails the run)."""
    lib = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                         text=True).stdout.strip()
    assert Path(lib).is_file(), f"no libasan.so for gcc ({lib}): install gcc's libasan"
    from fmi3_fmus.fmi3_build import build_all

    build_all(tmp_path, ("-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                         "-fno-sanitize-recover=all"))
    names = [v.name for v in MODELS["Feedthrough"].variables]
    env = {**os.environ, "LD_PRELOAD": lib, "ASAN_OPTIONS": "detect_leaks=0",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"}
    p = subprocess.run([sys.executable, "-c", ASAN_RUN, str(tmp_path), *names],
                       capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0 and p.stdout.strip() == "clean", p.stderr[-4000:]
    assert "runtime error" not in p.stderr and "AddressSanitizer" not in p.stderr
