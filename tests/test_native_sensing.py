"""The estimator's sensing options in the native flavour (models/native/src/power.c) held
equal to src/maglev/power.py, and both estimator FMUs run with the options on.

Tolerances: the ADC chain (noise, conversion, clipping, averaging) and the inductive term
are elementwise operations and sequential sums written in the same order in both flavours,
so they must agree bit for bit. The meter's sums u.i and i.i are numpy dot products in
Python (BLAS: the kernel, FMA or not, is picked at run time) against C's sequential loops:
each sum of 6 products rounds within 6 ulp of the sum of |terms|, and P_z = P_elec - P_R -
L_hat i di/dt (then a window mean) carries that into outputs up to ~1e4 W. The terms of a
run are bounded by twice its largest output (1.2x for the random rows below), so
METER_ULPS = sum_ulps(12, 2) ulp of each output's largest magnitude over the run.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from helpers import Host, arr, ptr
from tolerances import METER_ULPS, STEP_ULPS, assert_close_rel, column_scale

from maglev import noise
from maglev.params import PAPER, PAPER_SCENARIO
from maglev.power import (
    OFFSETS,
    SENSING,
    Adc,
    PowerMeter,
    adc_convert,
    adc_lsb,
    inductive_power,
    reading_offsets,
)

LIFT = [f"{u}{j}" for u in "AC" for j in (1, 2, 3)]
SENSING_ORDER = ("L_hat", "adc_bits_u", "adc_bits_i", "adc_fs_u", "adc_fs_i", "adc_noise_u",
                 "adc_noise_i", "adc_samples", "dt", "offset_u", "offset_i", "offset_u_common")


@pytest.fixture(scope="module")
def lib(physics_lib):
    physics_lib.t_adc_lsb.restype = ctypes.c_double
    physics_lib.t_inductive_power.restype = ctypes.c_double
    return physics_lib


def svec(**over) -> np.ndarray:
    s = {**SENSING, **OFFSETS, "dt": PAPER_SCENARIO.dt, **over}
    return arr([float(s[n]) for n in SENSING_ORDER])


def test_defaults_are_the_same(lib):
    out = np.zeros(len(SENSING_ORDER))
    lib.t_sensing_defaults(ptr(out))
    assert out.tolist() == svec().tolist()
    assert SENSING["L_hat"] == 0.0                  # the paper's estimator


@pytest.mark.parametrize("bits,fs", [(1, 1.0), (12, 10.0), (16, 25.0), (24, 5.0), (32, 3.3)])
def test_conversion_bit_for_bit(lib, bits, fs):
    assert lib.t_adc_lsb(bits, ctypes.c_double(fs)) == adc_lsb(bits, fs)
    lsb = adc_lsb(bits, fs)
    rng = np.random.default_rng(bits)
    k = rng.integers(-2**(bits - 1), 2**(bits - 1), 2000)
    x = np.concatenate([rng.uniform(-1.5 * fs, 1.5 * fs, 20_000),  # clipping both ways
                        (k + 0.5) * lsb,                           # ties (to even)
                        k * lsb, [fs, -fs, fs - lsb / 2, -fs - lsb, 0.0, -0.0]])
    out = np.zeros_like(x)
    lib.t_adc_convert(ptr(x), len(x), ctypes.c_double(lsb), bits, ptr(out))
    assert np.array_equal(out, adc_convert(x, lsb, bits))


@pytest.mark.parametrize("bits,fs,noise_lsb,samples,stream", [
    (12, 10.0, 0.0, 1, "adc_u"), (12, 10.0, 1.0, 1, "adc_i"), (16, 25.0, 0.5, 4, "adc_u"),
    (14, 5.0, 2.0, 17, "adc_i"), (8, 1.0, 30.0, 3, "adc_u")])   # the last clips often
def test_adc_readings_bit_for_bit(lib, bits, fs, noise_lsb, samples, stream):
    n, seed = 1500, 13
    x = np.random.default_rng(3).uniform(-1.1 * fs, 1.1 * fs, (n, 6))
    out = np.zeros((n, 6))
    lib.t_adc_read(bits, ctypes.c_double(fs), ctypes.c_double(noise_lsb), samples,
                   ctypes.c_longlong(seed), ctypes.c_uint(noise.STREAMS[stream]), ptr(x), n,
                   ptr(out))
    adc = Adc(bits, fs, noise_lsb, samples, seed, noise.STREAMS[stream], 6)
    py = np.array([adc.read(row) for row in x])
    assert np.array_equal(out, py)
    if noise_lsb:
        assert not np.array_equal(py, adc_convert(x, adc.lsb, bits))   # noise really on


def test_inductive_power_bit_for_bit(lib):
    rng = np.random.default_rng(8)
    for _ in range(200):
        i, p = arr(rng.normal(0, 3, 6)), arr(rng.normal(0, 3, 6))
        h = float(rng.uniform(1e-6, 1e-4))
        assert lib.t_inductive_power(ptr(i), ptr(p), ctypes.c_double(h)) == \
            inductive_power(i, p, h)


def meter_pair(lib, model, opt, sens, u, i, h):
    """C and Python meter runs over the same samples: (n, 3) each."""
    n = len(u)
    out = np.zeros((n, 3))
    m = ctypes.create_string_buffer(1024)
    assert lib.t_sensing_meter_run(ptr(arr(opt)), ptr(sens), model.encode(), ptr(u), ptr(i),
                                   ptr(arr(h)), n, ptr(out), m) == 0, m.value
    kw = dict(zip(SENSING_ORDER, sens.tolist(), strict=True))
    for k in ("adc_bits_u", "adc_bits_i", "adc_samples"):
        kw[k] = int(kw[k])
    pm = PowerMeter(opt[0], model, opt[1], opt[2], opt[3], opt[4], opt[5], int(opt[6]),
                    int(opt[7]), **kw)
    py = np.array([pm.measure(u[k], i[k], h[k] if h[k] > 0 else None) for k in range(n)])
    return out, py


@pytest.mark.parametrize("model,opt,sens", [
    ("adc", [2.65, 0.0, 0, 0, 0, 0, 1, 3], dict(adc_noise_u=0.8, adc_noise_i=1.5)),
    ("adc", [2.6, 0.0, 0, 0, 0, 0, 5, 4], dict(adc_bits_u=12, adc_bits_i=10, adc_fs_u=20.0,
                                               adc_fs_i=4.0, adc_noise_u=0.5,
                                               adc_noise_i=0.5, adc_samples=8,
                                               L_hat=1.5e-3)),
    ("none", [2.65, 0.0, 0, 0, 0, 0, 1, 0], dict(L_hat=1.5e-3)),
    ("paper", [2.65, 0.001, 0, 0, 0, 0, 3, 2], dict(L_hat=1e-3)),
    ("sensor", [2.65, 0.0, 0.01, 0.002, 1e-3, 1e-4, 1, 6], dict(L_hat=2e-3)),
    # the reading offsets before each error model
    ("none", [2.65, 0.0, 0, 0, 0, 0, 1, 5], dict(offset_u=2e-3, offset_i=1e-3)),
    ("adc", [2.65, 0.0, 0, 0, 0, 0, 2, 7], dict(offset_u=2e-3, offset_i=1e-3,
                                               offset_u_common=-1.5e-3, adc_noise_u=0.5)),
    ("paper", [2.65, 0.001, 0, 0, 0, 0, 1, 8], dict(offset_u_common=3e-3)),
])
def test_meter_with_sensing_equals_python(lib, model, opt, sens):
    rng = np.random.default_rng(21)
    n = 3000
    u, i = rng.uniform(-30, 30, (n, 6)), rng.uniform(-6, 6, (n, 6))   # both ADCs clip
    h = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(5e-6, 2e-5, n))  # 0: dt
    c, py = meter_pair(lib, model, opt, svec(**sens), u, i, h)
    assert_close_rel(c, py, METER_ULPS, column_scale(py), "C vs Python meter")
    assert np.abs(py).max() > 10.0


def test_refusals_are_the_same_messages(lib):
    """Each bad sensing parameter refused by both, with the same words."""
    m = ctypes.create_string_buffer(1024)
    opt = arr([2.65, 0.0, 0, 0, 0, 0, 1, 0])
    cases = [("L_hat", -1e-3), ("L_hat", float("nan")), ("adc_noise_u", -0.5),
             ("adc_noise_i", float("inf")), ("adc_fs_u", 0.0), ("adc_fs_i", -5.0),
             ("dt", 0.0), ("adc_bits_u", 0), ("adc_bits_i", 33), ("adc_samples", 0),
             ("adc_samples", 1025), ("offset_u", -1e-3), ("offset_i", float("nan")),
             ("offset_u_common", float("inf"))]
    one = np.zeros(6)
    for name, v in cases:
        assert lib.t_sensing_meter_run(ptr(opt), ptr(svec(**{name: v})), b"adc", ptr(one),
                                       ptr(one), ptr(arr([0.0])), 1, ptr(np.zeros(3)), m) != 0
        kw = {name: int(v) if name.startswith(("adc_bits", "adc_samples")) else v}
        with pytest.raises(ValueError) as e:
            PowerMeter(2.65, "adc", **kw)
        assert m.value.decode() == str(e.value)
        assert m.value.decode().startswith(f"parameter {name} = ")
    assert lib.t_sensing_meter_run(ptr(opt), ptr(svec()), b"adcx", ptr(one), ptr(one),
                                   ptr(arr([0.0])), 1, ptr(np.zeros(3)), m) != 0
    assert b"is not one of none, paper, sensor, adc" in m.value


# --- both estimator FMUs with the options on -------------------------------------------------
OPTIONS = {"error_model": "adc", "adc_bits_u": 12, "adc_bits_i": 12, "adc_fs_u": 20.0,
           "adc_fs_i": 4.0, "adc_noise_u": 0.7, "adc_noise_i": 1.2, "adc_samples": 4,
           "L_hat": 1.5e-3, "window": 3, "seed": 5, "offset_u": 2e-3, "offset_i": 1e-3,
           "offset_u_common": 5e-4}


def fmu_run(path, u, i, h):
    """Inputs set before each step; the outputs after step k come from the inputs of k."""
    host = Host(path)
    host.init(**OPTIONS)
    vr = [host.vr[f"u_{c}"].valueReference for c in LIFT] + \
        [host.vr[f"i_{c}"].valueReference for c in LIFT]
    out_vr = [host.vr[n].valueReference for n in ("P_z", "P_elec", "P_R")]
    t, rows = 0.0, []
    for k in range(len(u)):
        host.fmu.setReal(vr, list(u[k]) + list(i[k]))
        host.fmu.doStep(t, h[k])
        t += h[k]
        rows.append(host.fmu.getReal(out_vr))
    host.fmu.terminate()
    host.fmu.freeInstance()
    return np.array(rows)


def test_both_estimator_fmus_with_the_options_on_are_equal(python_fmus, native_fmus):
    rng = np.random.default_rng(4)
    n = 400
    t = np.arange(n) * 1e-5
    # a hover-like drive: coil currents of a few A with a ripple, voltages R i plus a bit
    i = 3.0 * np.sin(2 * np.pi * 50 * t[:, None] + np.arange(6)) + rng.normal(0, 0.01, (n, 6))
    u = PAPER.R * i + rng.normal(0, 0.05, (n, 6))
    i[n // 2] = 5.0                     # a sample beyond full scale: clipped
    h = np.where(np.arange(n) % 7 == 0, 2e-5, 1e-5)   # a varying step: di/dt uses it
    py, nat = fmu_run(python_fmus["PowerEstimator"], u, i, h), \
        fmu_run(native_fmus["PowerEstimator"], u, i, h)
    assert_close_rel(nat, py, METER_ULPS, column_scale(py), "native vs pythonfmu")
    # and the FMUs compute what maglev.power computes
    pm = PowerMeter(PAPER.R, "adc", PAPER_SCENARIO.power_err, window=3, seed=5,
                    **{k: v for k, v in OPTIONS.items()
                       if k.startswith(("adc_", "offset_")) or k == "L_hat"})
    ref = np.array([pm.measure(u[k], i[k], h[k]) for k in range(n)])
    assert np.array_equal(py, ref)
    assert_close_rel(nat, ref, METER_ULPS, column_scale(ref), "native vs maglev.power")
    # the options are on: the L_hat term is large against the exact power u.i - R i^2
    exact = (u * i).sum(1) - PAPER.R * (i * i).sum(1)
    assert np.max(np.abs(py[:, 0] - exact)) > 1.0


# --- the reading offsets -----------------------------------------------------------------------
def test_reading_offsets_are_the_streams_uniforms_in_both_flavours(lib):
    """Each channel's offset from its own stream, computed here from the generator itself:
    offset (2 r - 1) (+ the common one on u), r the top 53 bits of the raw outputs; C draws
    the same (exact by design: the same integer recurrence and the same two roundings)."""
    n, seed, ou, oi, oc = 6, 11, 2e-3, 1e-3, -4e-4
    r = noise.uniforms(noise.generator(seed, noise.STREAMS["power_offset"]).random_raw(2 * n))
    want = np.concatenate([ou * (2.0 * r[:n] - 1.0) + oc, oi * (2.0 * r[n:] - 1.0)])
    off_u, off_i = reading_offsets(n, ou, oi, oc, seed, noise.STREAMS["power_offset"])
    assert np.array_equal(np.array(off_u + off_i), want)
    out, m = np.zeros(2 * n), ctypes.create_string_buffer(1024)
    assert lib.t_reading_offsets(n, ctypes.c_double(ou), ctypes.c_double(oi),
                                 ctypes.c_double(oc), ctypes.c_longlong(seed),
                                 ctypes.c_uint(noise.STREAMS["power_offset"]), ptr(out), m) == 0
    assert np.array_equal(out, want)
    assert np.all(np.abs(want[:n] - oc) <= ou) and np.all(np.abs(want[n:]) <= oi)
    assert reading_offsets(n, 0.0, 0.0, 0.0, seed, 4) is None       # off: readings untouched


def test_the_estimators_power_error_is_the_offsets_by_hand():
    """A common 2 mV on every u and +1 mA on every i (offset_i's draws replaced by hand),
    six lift coils at 1.5 A and 4 V: P_elec gains 6 (2e-3 * 1.5 + 4 * 1e-3 + 2e-6) =
    0.042012 W, P_R gains R 6 (2 * 1.5 * 1e-3 + 1e-6) = 0.018006 R W (model none, window 1)."""
    u, i = np.full(6, 4.0), np.full(6, 1.5)
    pm = PowerMeter(PAPER.R, "none", offset_u_common=2e-3)
    pm.offsets = (pm.offsets[0], [1e-3] * 6)
    P_z, P_elec, P_R = pm.measure(u, i)
    exact = PowerMeter(PAPER.R, "none").measure(u, i)
    # a rounding comparison: six terms of ~6 W each side (a few ulp of 40 W)
    assert P_elec - exact[1] == pytest.approx(0.042012, abs=64 * 2.2e-16 * 40)
    assert P_R - exact[2] == pytest.approx(0.018006 * PAPER.R, abs=64 * 2.2e-16 * 40)
    assert P_z == pytest.approx(P_elec - P_R, abs=0)


PLANT_OFFSETS = {"offset_u": 2e-3, "offset_i": 1e-3, "offset_u_common": -5e-4, "seed": 3}


def plant_readings(path, n: int = 40, **values) -> np.ndarray:
    """u_* and i_meas_* of a resting plant fed 1.5 A on A1..A3 and -1.5 A on C1..C3 (less
    than its weight), after each of n steps: (n, 24)."""
    host = Host(path)
    host.init(**values)
    coils = [f"{u}{j}" for u in "ABCD" for j in (1, 2, 3)]
    cmd = [host.vr[f"i_{c}"].valueReference for c in coils]
    out = [host.vr[f"u_{c}"].valueReference for c in coils] + \
        [host.vr[f"i_meas_{c}"].valueReference for c in coils]
    rows = []
    for _ in range(n):
        host.fmu.setReal(cmd, [1.5] * 3 + [0.0] * 3 + [-1.5] * 3 + [0.0] * 3)
        host.run(1)
        rows.append(host.fmu.getReal(out))
    host.fmu.terminate()
    host.fmu.freeInstance()
    return np.array(rows)


def test_the_plants_readings_carry_their_offsets_in_both_flavours(python_fmus, native_fmus):
    """The plant's u_* and i_meas_* (what the drives read) with reading offsets: each output
    is the offset-free one plus its channel's offset, written out here from the generator
    (stream plant_offset: u channels first, then i); the offsets are added last, so the
    difference is the offset to one rounding of the reading (1 ulp of its largest |value|).
    Both flavours agree as their plants do (STEP_ULPS of each group's scale)."""
    r = noise.uniforms(noise.generator(3, noise.STREAMS["plant_offset"]).random_raw(24))
    want = np.concatenate([2e-3 * (2.0 * r[:12] - 1.0) - 5e-4, 1e-3 * (2.0 * r[12:] - 1.0)])
    runs = {}
    for flavour, fmus in (("python", python_fmus), ("native", native_fmus)):
        on = plant_readings(fmus["MaglevPlanarMotor"], **PLANT_OFFSETS)
        off = plant_readings(fmus["MaglevPlanarMotor"], seed=3)
        for j in range(24):
            assert_close_rel(on[:, j] - off[:, j], np.full(len(on), want[j]), 1,
                             np.abs(off[:, j]).max() + abs(want[j]), f"{flavour} channel {j}")
        runs[flavour] = on
    for sl in (slice(0, 12), slice(12, 24)):
        assert_close_rel(runs["native"][:, sl], runs["python"][:, sl], STEP_ULPS,
                         np.abs(runs["python"][:, sl]).max(), "native vs pythonfmu readings")


@pytest.mark.parametrize("name, value, text", [
    ("offset_u", -1e-3, "parameter offset_u = -0.001 must be a finite number >= 0"),
    ("offset_u_common", float("nan"), "parameter offset_u_common = nan is not a finite number")])
@pytest.mark.parametrize("model", ["MaglevPlanarMotor", "PowerEstimator"])
def test_bad_offsets_are_refused_alike_by_both_flavours(python_fmus, native_fmus, model, name,
                                                        value, text):
    for fmus in (python_fmus, native_fmus):
        h = Host(fmus[model])
        with pytest.raises(Exception, match=r"status 3 \(error\)"):
            h.init(**{name: value})
        assert any(f"{model}: {text}" in m for s, m in h.messages if s == 3), h.messages
        h.fmu.freeInstance()
