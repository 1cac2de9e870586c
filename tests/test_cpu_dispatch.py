"""Same bytes on every machine: the stepping path of src/maglev does not depend on the CPU's
run-time dispatch (docs/native.md, "CPU dispatch").

One worker (this file run as a script) computes the C-vs-Python equality runs (plant with
the default and several options, the meter with its sensing options) and Python-only runs
(the closed loop of the paper's setup, the observer's loop, a mover with a centre-of-mass
offset dropping onto its corners), and saves every array. The test
runs the worker in subprocesses under the default environment, under other OpenBLAS kernels
(OPENBLAS_CORETYPE) and with numpy's dispatched SIMD kernels off (NPY_DISABLE_CPU_FEATURES:
baseline only), and asserts that the Python results are the same bytes in every variant and
equal to the C flavour's, bit for bit, in every variant.

Each variant proves that it took effect: OpenBLAS names its kernel (OPENBLAS_VERBOSE=2) and
numpy reports the kernel it runs for complex multiplication (numpy.lib.introspect).
"""

from __future__ import annotations

import ctypes
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# OpenBLAS kernels for older x86_64 cores run on any x86_64 CPU (a newer one than the machine
# would stop on an illegal instruction); Haswell is the default on AVX2 machines.
CORETYPES = ("Haswell", "Sandybridge", "Prescott")
# every dispatched target of numpy 2.x on x86_64 (numpy refuses the baseline X86_V2)
NPY_TARGETS = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"


# --- the worker -------------------------------------------------------------------------------
# Self-contained (the equality tests' own helpers evolve with their tolerances); the C entry
# points are those of tests/native_physics (testapi.c, electrics.c, sensing.c).
D = ctypes.POINTER(ctypes.c_double)
SENSING_ORDER = ("L_hat", "adc_bits_u", "adc_bits_i", "adc_fs_u", "adc_fs_i", "adc_noise_u",
                 "adc_noise_i", "adc_samples", "dt")


def _ptr(a):
    return np.ascontiguousarray(a, dtype=float).ctypes.data_as(D)


def _pvec(params):
    from maglev.params import COIL_MODELS, FIELD_MODELS

    order = ("tau", "K_f0", "K2", "K3", "m", "g", "R", "n_turns", "h_coil", "L_side",
             "c_bundle", "side_spacing", "Y0", "X0", "Ixx", "Iyy", "Izz", "field_model",
             "halbach_order", "coil_model")
    names = {"field_model": FIELD_MODELS, "coil_model": COIL_MODELS}
    return np.array([float(names[n].index(getattr(params, n)) if n in names
                           else getattr(params, n)) for n in order])


def _meter_cases(lib):
    from maglev.params import PAPER_SCENARIO
    from maglev.power import SENSING, PowerMeter

    cases = {   # model, (R_hat, power_err, sigma_u, sigma_i, lsb_u, lsb_i, window, seed), sensing
        "adc": ("adc", [2.65, 0.0, 0, 0, 0, 0, 1, 3], dict(adc_noise_u=0.8, adc_noise_i=1.5)),
        "none": ("none", [2.65, 0.0, 0, 0, 0, 0, 1, 0], dict(L_hat=1.5e-3)),
        "paper": ("paper", [2.65, 0.001, 0, 0, 0, 0, 3, 2], dict(L_hat=1e-3)),
        "sensor": ("sensor", [2.65, 0.0, 0.01, 0.002, 1e-3, 1e-4, 1, 6], dict(L_hat=2e-3)),
    }
    rng = np.random.default_rng(21)
    n = 2000
    u, i = rng.uniform(-30, 30, (n, 6)), rng.uniform(-6, 6, (n, 6))
    h = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(5e-6, 2e-5, n))   # 0: dt
    for name, (model, opt, sens) in cases.items():
        kw = {**SENSING, "dt": PAPER_SCENARIO.dt, **sens}
        c = np.zeros((n, 3))
        assert lib.t_sensing_meter_run(_ptr(opt), _ptr([kw[k] for k in SENSING_ORDER]),
                                       model.encode(), _ptr(u), _ptr(i), _ptr(h), n,
                                       c.ctypes.data_as(D), ctypes.create_string_buffer(1024)) == 0
        pm = PowerMeter(opt[0], model, *opt[1:6], int(opt[6]), int(opt[7]), **kw)
        py = np.array([pm.measure(u[k], i[k], h[k] if h[k] > 0 else None) for k in range(n)])
        yield f"meter_{name}", (c, py)


def _plant_pair(lib, currents, free=(False, False, True, False, False, False),
                q0=(0.0,) * 6, h=1e-5, **kw):
    """C (t_plant_run_options) and Python runs of the plant: per step q, qd, u, i, wrench,
    contact, v_impact, touchdowns, T (57 values)."""
    from maglev.dynamics import Body
    from maglev.params import PAPER
    from maglev.plant import LoopOptions, Plant, ThermalOptions

    lo, t = kw.get("loop", LoopOptions()), kw.get("temps", ThermalOptions())
    opt = [kw.get("inductance", 0.0), kw.get("amp_err", 0.0), float(kw.get("amp_per_coil", 0)),
           kw.get("seed", 0), kw.get("n_sub", 1), kw.get("M_adjacent", 0.0),
           kw.get("M_outer", 0.0), lo.loop_rate, lo.bandwidth, lo.U_max, lo.gain_err,
           lo.offset_err, lo.noise_rms, lo.noise_bandwidth, float(t.enabled), t.alpha_R,
           t.T_coil0, t.T_mover, t.C_th, t.R_th, t.beta_Kf, t.T_magnet0, t.T_magnet_ref,
           t.T_magnet_drift]
    n = len(currents)
    c = np.zeros((n, 57))
    msg = ctypes.create_string_buffer(1024)
    assert lib.t_plant_run_options(_ptr(_pvec(PAPER)), (ctypes.c_int * 6)(*map(int, free)),
                                   ctypes.c_double(0.0), _ptr(q0), _ptr(opt),
                                   kw.get("amp_dist", "uniform").encode(),
                                   kw.get("amplifier", "ideal").encode(), _ptr(currents), n,
                                   ctypes.c_double(h), c.ctypes.data_as(D), msg) == 0, msg.value
    pl = Plant(PAPER, Body.from_params(PAPER, free=free), np.array(q0, float), **kw)
    py = np.zeros((n, 57))
    for k in range(n):
        pl.step(currents[k], h)
        mv = pl.mover
        py[k] = [*mv.q, *mv.qd, *pl.u, *pl.i, *pl.wrench, mv.contact, mv.v_impact,
                 mv.touchdowns, *pl.T]
    return c, py


def _hover(z_hat, n, jitter=0.0):
    from maglev.commutation import coil_currents
    from maglev.params import PAPER

    base = coil_currents(PAPER.m * PAPER.g, z_hat, 0.0, 0.0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                         PAPER.K3)
    return base * (1 + jitter * np.random.default_rng(0).standard_normal((n, 1)))


def _plant_cases(lib):
    from maglev import strategy
    from maglev.params import PAPER
    from maglev.plant import LoopOptions, ThermalOptions

    z_cf = strategy.false_gap(1e-3, PAPER.tau)
    cur = np.vstack([_hover(z_cf, 1500), np.zeros((1500, 12))])
    yield "plant_paper", _plant_pair(lib, cur, amp_err=0.005, seed=3)
    cur = np.vstack([_hover(0.8e-3, 600, 0.01), np.zeros((900, 12))])
    yield "plant_per_coil", _plant_pair(lib, cur, amp_per_coil=True, amp_err=0.005,
                                        amp_dist="gaussian", seed=5)
    yield "plant_inductance_nsub", _plant_pair(lib, cur, n_sub=3, inductance=1.5e-3,
                                               amp_err=0.005)
    cur = _hover(1e-3, 200, 0.02)
    yield "plant_xyz_free", _plant_pair(lib, cur, free=(True, True, True, False, False, False),
                                        q0=(1e-3, -2e-3, 1e-3, 0, 0, 0))
    yield "plant_all_free", _plant_pair(lib, cur[:40], free=(True,) * 6,
                                        q0=(1e-3, -2e-3, 3e-3, 0.01, -0.02, 0.03))
    hot = ThermalOptions(enabled=True, T_coil0=300.0, T_mover=295.0, T_magnet0=305.0,
                         T_magnet_drift=2.0, C_th=0.05)
    cur = np.vstack([_hover(0.8e-3, 400, 0.01), np.zeros((400, 12))])
    yield "plant_coupled_hot", _plant_pair(lib, cur, inductance=1.5e-3, M_adjacent=2e-4,
                                           M_outer=5e-5, amp_err=0.005, seed=2, temps=hot)
    yield "plant_current_loop", _plant_pair(lib, cur[:150], amplifier="current_loop",
                                            inductance=1.5e-3, M_adjacent=2e-4, M_outer=5e-5,
                                            seed=4, temps=hot,
                                            loop=LoopOptions(gain_err=0.01, offset_err=0.01,
                                                             noise_rms=0.02))


def _python_cases():
    from maglev import closed_loop, observer
    from maglev.dynamics import Body, Mover
    from maglev.params import PAPER, PAPER_SCENARIO
    from maglev.plant import Plant

    ctl, plant, meter = closed_loop.paper_setup(PAPER, PAPER_SCENARIO)
    run = closed_loop.simulate(ctl, plant, meter, 0.03, PAPER_SCENARIO.dt, 0.02)
    yield "closed_loop_paper", np.array([run[k] for k in sorted(run)])
    body = Body.from_params(PAPER, free=(False, False, True, True, True, False),
                            com=(0.004, -0.003, 0.012), foot=(0.1, 0.1))
    mv = Mover(PAPER, body, np.array([0, 0, 6e-4, 0.002, 0.003, 0]))   # drops onto a corner
    rows = []
    for _ in range(80):
        mv.step(np.zeros(12), 1e-4)
        rows.append([*mv.q, *mv.qd, mv.contact, mv.v_impact, mv.touchdowns, mv.contact_force()])
    assert rows[-1][14] >= 1
    yield "mass_corner_drop", np.array(rows)
    logic = observer.ObserverLogic(observer.ObserverSettings(seed=3))
    plant = Plant(PAPER, Body.from_params(PAPER), np.zeros(6), amp_err=0.005, seed=1)
    run = observer.simulate(logic, plant, 0.03, 1e-5, 0.0, 0.025)
    yield "observer_loop", np.array([run[k] for k in sorted(run)])


def worker(lib_path: str, out: str) -> None:
    sys.path.insert(0, str(HERE))
    lib = ctypes.CDLL(lib_path)
    arrays = {}
    for name, (c, py) in (*_meter_cases(lib), *_plant_cases(lib)):
        arrays[f"{name}.c"], arrays[f"{name}.py"] = c, py
    for name, py in _python_cases():
        arrays[f"{name}.py"] = py
    np.savez(out, **arrays)


# --- the test ---------------------------------------------------------------------------------
def _run_variant(lib_path: str, out: Path, env_over: dict) -> str:
    env = {k: v for k, v in os.environ.items()      # the variant's settings only
           if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    env.update(env_over, OPENBLAS_VERBOSE="2")
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import test_cpu_dispatch as t; "
            "from numpy.lib.introspect import opt_func_info as o; "
            "print('complex multiply:', o('multiply', 'complex128')['multiply']['DDD']"
            "['current']); t.worker(sys.argv[2], sys.argv[3])")
    res = subprocess.run([sys.executable, "-c", code, str(HERE), lib_path, str(out)],
                         env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"{env_over}: the worker failed:\n{res.stderr[-3000:]}"
    return res.stdout + res.stderr


def test_same_bytes_under_every_cpu_dispatch_variant(physics_lib, tmp_path):
    variants = {"default": {}}
    variants.update({f"OPENBLAS_CORETYPE={c}": {"OPENBLAS_CORETYPE": c} for c in CORETYPES})
    variants["NPY_DISABLE_CPU_FEATURES"] = {"NPY_DISABLE_CPU_FEATURES": NPY_TARGETS}
    results = {}
    for name, env in variants.items():
        out = tmp_path / f"{len(results)}.npz"
        log = _run_variant(physics_lib._name, out, env)
        if "OPENBLAS_CORETYPE" in env:     # the kernel asked for (or its older equivalent)
            core = re.search(r"Core: (\w+)", log)
            assert core, f"{name}: OpenBLAS did not name its kernel:\n{log}"
            if env["OPENBLAS_CORETYPE"] != "Prescott":      # Prescott's kernel is Katmai
                assert core.group(1) == env["OPENBLAS_CORETYPE"], log
        if "NPY_DISABLE_CPU_FEATURES" in env:
            assert "complex multiply: baseline" in log, log
        with np.load(out) as z:
            results[name] = {k: z[k] for k in z.files}
    ref = results["default"]
    for name, arrays in results.items():
        assert arrays.keys() == ref.keys()
        for key, a in arrays.items():
            assert a.tobytes() == ref[key].tobytes(), f"{key}: {name} differs from the default"
            if key.endswith(".c"):             # C and Python: the same expressions, same libm
                py = arrays[key[:-2] + ".py"]
                assert a.tobytes() == py.tobytes(), \
                    f"{key[:-2]} ({name}): C and Python differ by up to {np.abs(a - py).max()!r}"


if __name__ == "__main__":
    worker(sys.argv[1], sys.argv[2])
