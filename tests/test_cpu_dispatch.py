"""Same bytes on every machine: the stepping path of src/maglev does not depend on the CPU's
run-time dispatch (docs/native.md, "CPU dispatch").

One worker (this file run as a script) computes the C-vs-Python equality runs (plant with
the default and several options, among them a Halbach field with the rotations free, the
meter with its sensing options) and Python-only runs (the closed loop of the paper's setup,
the observer's loop, a mover with a centre-of-mass offset dropping onto its corners), and
saves every array. The tests run the worker in subprocesses under the default environment,
under other OpenBLAS kernels (OPENBLAS_CORETYPE) with one or two OpenBLAS threads and with
numpy's dispatched SIMD kernels off (NPY_DISABLE_CPU_FEATURES: baseline only), and assert
that the Python results are the same bytes in every variant and equal to the C flavour's,
bit for bit, in every variant; the paper scenario runs through `cosim run` (pythonfmu
flavour, its first 20 ms) under two of the variants, its CSV the default's bytes.

glibc's libm dispatches too: exp, log, sin, cos, ... have FMA and SSE2 variants, chosen at
load time by the CPU (GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA picks SSE2 on an FMA
machine), that differ in the last bit of ~0.05 % of their results. Both flavours call libm,
so a machine without FMA gets other bytes than one with it (the paper CSV: z within 5 ulp);
what holds on every machine, and is asserted, is C = Python bit for bit under either
variant.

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
import pytest

HERE = Path(__file__).resolve().parent
# OpenBLAS kernels for older x86_64 cores run on any x86_64 CPU (a newer one than the machine
# would stop on an illegal instruction: SkylakeX, Cooperlake, SapphireRapids need AVX-512);
# Haswell is the default on AVX2 machines (Zen too), Prescott's kernel is Katmai. The
# thread count: OpenBLAS splits larger products over its threads.
# every dispatched target of numpy 2.x on x86_64 (numpy refuses the baseline X86_V2)
NPY_TARGETS = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"
VARIANTS = {
    "default": {},
    "OPENBLAS_CORETYPE=Haswell, 2 threads": dict(OPENBLAS_CORETYPE="Haswell",
                                                 OPENBLAS_NUM_THREADS="2"),
    "OPENBLAS_CORETYPE=Sandybridge, 1 thread": dict(OPENBLAS_CORETYPE="Sandybridge",
                                                    OPENBLAS_NUM_THREADS="1"),
    "OPENBLAS_CORETYPE=Nehalem, 2 threads": dict(OPENBLAS_CORETYPE="Nehalem",
                                                 OPENBLAS_NUM_THREADS="2"),
    # the oldest x86_64 machine: OpenBLAS's Katmai kernel, numpy's baseline (SSE4.2) only
    "baseline: OPENBLAS_CORETYPE=Prescott, NPY_DISABLE_CPU_FEATURES, 1 thread": dict(
        OPENBLAS_CORETYPE="Prescott", NPY_DISABLE_CPU_FEATURES=NPY_TARGETS,
        OPENBLAS_NUM_THREADS="1"),
}
# glibc's libm without its FMA / AVX2 / FMA4 variants (SSE2 ones)
LIBM_SSE2 = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX,-FMA4"}
DISPATCH_VARIABLES = ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "NPY_DISABLE_CPU_FEATURES",
                      "NPY_ENABLE_CPU_FEATURES", "GLIBC_TUNABLES")


# --- the worker -------------------------------------------------------------------------------
# The C entry points are those of tests/native_physics (testapi.c, electrics.c, sensing.c);
# their argument vectors' orders come from where the other tests declare them (a vector
# shorter than the C side reads would hand it whatever lies beyond: garbage that differs
# between runs).
D = ctypes.POINTER(ctypes.c_double)


def _ptr(a):
    return np.ascontiguousarray(a, dtype=float).ctypes.data_as(D)


def _meter_cases(lib):
    from test_native_sensing import SENSING_ORDER

    from maglev.params import PAPER_SCENARIO
    from maglev.power import OFFSETS, SENSING, PowerMeter

    cases = {   # model, (R_hat, power_err, sigma_u, sigma_i, lsb_u, lsb_i, window, seed), sensing
        "adc": ("adc", [2.65, 0.0, 0, 0, 0, 0, 1, 3], dict(adc_noise_u=0.8, adc_noise_i=1.5)),
        "none": ("none", [2.65, 0.0, 0, 0, 0, 0, 1, 0], dict(L_hat=1.5e-3)),
        "paper": ("paper", [2.65, 0.001, 0, 0, 0, 0, 3, 2], dict(L_hat=1e-3)),
        "sensor": ("sensor", [2.65, 0.0, 0.01, 0.002, 1e-3, 1e-4, 1, 6], dict(L_hat=2e-3)),
        "offsets": ("paper", [2.65, 0.001, 0, 0, 0, 0, 1, 4],
                    dict(offset_u=0.05, offset_i=0.01, offset_u_common=0.02)),
    }
    rng = np.random.default_rng(21)
    n = 2000
    u, i = rng.uniform(-30, 30, (n, 6)), rng.uniform(-6, 6, (n, 6))
    h = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(5e-6, 2e-5, n))   # 0: dt
    for name, (model, opt, sens) in cases.items():
        kw = {**SENSING, **OFFSETS, "dt": PAPER_SCENARIO.dt, **sens}
        c = np.zeros((n, 3))
        assert lib.t_sensing_meter_run(_ptr(opt), _ptr([kw[k] for k in SENSING_ORDER]),
                                       model.encode(), _ptr(u), _ptr(i), _ptr(h), n,
                                       c.ctypes.data_as(D), ctypes.create_string_buffer(1024)) == 0
        pm = PowerMeter(opt[0], model, *opt[1:6], int(opt[6]), int(opt[7]), **kw)
        py = np.array([pm.measure(u[k], i[k], h[k] if h[k] > 0 else None) for k in range(n)])
        yield f"meter_{name}", (c, py)


def _plant_pair(lib, currents, free=(False, False, True, False, False, False),
                q0=(0.0,) * 6, h=1e-5, params=None, **kw):
    """C (t_plant_run_options) and Python runs of the plant (params: PAPER by default): per
    step q, qd, u, i, wrench, contact, v_impact, touchdowns, T (57 values)."""
    from helpers import pvec

    from maglev.dynamics import Body
    from maglev.params import PAPER
    from maglev.plant import LoopOptions, Plant, ThermalOptions

    params = params or PAPER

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
    assert lib.t_plant_run_options(_ptr(pvec(params)), (ctypes.c_int * 6)(*map(int, free)),
                                   ctypes.c_double(0.0), _ptr(q0), _ptr(opt),
                                   kw.get("amp_dist", "uniform").encode(),
                                   kw.get("amplifier", "ideal").encode(), _ptr(currents), n,
                                   ctypes.c_double(h), c.ctypes.data_as(D), msg) == 0, msg.value
    pl = Plant(params, Body.from_params(params, free=free), np.array(q0, float), **kw)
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
    cur = np.vstack([_hover(z_cf, 1000), np.zeros((600, 12))])    # lands at step 1401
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
    # the Halbach field's wave sums with the basis rotated at every step (all six free, one
    # amplifier error per coil; ~45 ms a step in Python at order 5)
    yield "plant_halbach_rotations_free", _plant_pair(
        lib, cur[:20] * 1.02, free=(True,) * 6, q0=(1e-3, 0.0, 0.8e-3, 2e-3, -1e-3, 0.01),
        amp_err=0.005, amp_per_coil=True, seed=3,
        params=PAPER.with_(field_model="halbach", halbach_order=5))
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


# --- the tests --------------------------------------------------------------------------------
def _variant_env(env_over: dict) -> dict:
    """This process's environment without any dispatch setting, then the variant's."""
    env = {k: v for k, v in os.environ.items() if k not in DISPATCH_VARIABLES}
    env.update(env_over, OPENBLAS_VERBOSE="2")
    return env


def _run_variant(lib_path: str, out: Path, env_over: dict) -> str:
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import test_cpu_dispatch as t; "
            "from numpy.lib.introspect import opt_func_info as o; "
            "print('complex multiply:', o('multiply', 'complex128')['multiply']['DDD']"
            "['current']); t.worker(sys.argv[2], sys.argv[3])")
    res = subprocess.run([sys.executable, "-c", code, str(HERE), lib_path, str(out)],
                         env=_variant_env(env_over), capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, f"{env_over}: the worker failed:\n{res.stderr[-3000:]}"
    return res.stdout + res.stderr


def _check_took_effect(name: str, env: dict, log: str) -> None:
    core = re.search(r"Core: (\w+)", log)
    assert core, f"{name}: OpenBLAS did not name its kernel:\n{log}"
    if "OPENBLAS_CORETYPE" in env:         # the kernel asked for (or its older equivalent)
        expect = {"Prescott": "Katmai"}.get(env["OPENBLAS_CORETYPE"], env["OPENBLAS_CORETYPE"])
        assert core.group(1) == expect, log
    if "NPY_DISABLE_CPU_FEATURES" in env:
        assert "complex multiply: baseline" in log, log


@pytest.fixture(scope="module")
def worker_runs(physics_lib, tmp_path_factory) -> dict[str, dict[str, np.ndarray]]:
    """The worker's arrays under each variant (VARIANTS, and glibc's libm without FMA)."""
    tmp = tmp_path_factory.mktemp("cpu_dispatch")
    results, default_core = {}, None
    for name, env in {**VARIANTS, "libm SSE2": LIBM_SSE2}.items():
        if default_core and env.get("OPENBLAS_CORETYPE") == default_core:
            continue                       # the default's own kernel: nothing new to run
        out = tmp / f"{len(results)}.npz"
        log = _run_variant(physics_lib._name, out, env)
        _check_took_effect(name, env, log)
        if name == "default":
            default_core = re.search(r"Core: (\w+)", log).group(1)   # (checked: it names it)
        with np.load(out) as z:
            results[name] = {k: z[k] for k in z.files}
    return results


def _assert_c_equals_python(name: str, arrays: dict) -> None:
    for key, a in arrays.items():
        if key.endswith(".c"):             # C and Python: the same expressions, same libm
            py = arrays[key[:-2] + ".py"]
            assert a.tobytes() == py.tobytes(), \
                f"{key[:-2]} ({name}): C and Python differ by up to {np.abs(a - py).max()!r}"


def test_same_bytes_under_every_cpu_dispatch_variant(worker_runs):
    ref = worker_runs["default"]
    for name, arrays in worker_runs.items():
        if name == "libm SSE2":
            continue
        assert arrays.keys() == ref.keys()
        for key, a in arrays.items():
            assert a.tobytes() == ref[key].tobytes(), f"{key}: {name} differs from the default"
        _assert_c_equals_python(name, arrays)


def test_c_equals_python_under_either_libm_variant(worker_runs):
    """Whichever variant of exp, sin, cos, ... glibc picks for the CPU, the two flavours
    take the same one (both call libm): C = Python bit for bit. (Against the default the
    bytes may differ: a machine without FMA differs from one with it in the last bits.)"""
    arrays = worker_runs["libm SSE2"]
    assert arrays.keys() == worker_runs["default"].keys()
    _assert_c_equals_python("libm SSE2", arrays)


def test_paper_scenario_csv_same_bytes_under_dispatch_variants(python_fmus, tmp_path):
    """`cosim run` of the paper scenario (pythonfmu flavour: the plant and meter in numpy),
    its first 20 ms (the rise with the amplifier and power errors on), under the default and
    two variants: the CSV is the same bytes."""
    fmu_dir = next(iter(python_fmus.values())).parent
    scenario = HERE.parent / "scenarios" / "paper_takeoff_hover_landing.json"
    csv = {}
    for name in ("default", "OPENBLAS_CORETYPE=Nehalem, 2 threads",
                 "baseline: OPENBLAS_CORETYPE=Prescott, NPY_DISABLE_CPU_FEATURES, 1 thread"):
        out = tmp_path / str(len(csv))
        res = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(scenario),
                              "--fmu-dir", str(fmu_dir), "-o", str(out), "--no-plots", "-q",
                              "--stop-time", "0.02"], cwd=HERE.parent,
                             env=_variant_env(VARIANTS[name]), capture_output=True, text=True,
                             timeout=600)
        assert res.returncode == 0, f"{name}: cosim run failed:\n{res.stderr[-3000:]}"
        csv[name] = (out / "paper_takeoff_hover_landing.csv").read_bytes()
    assert csv["default"].count(b"\n") == 2002           # header and 2001 rows
    for name, data in csv.items():
        assert data == csv["default"], f"the paper CSV under {name} differs from the default"


if __name__ == "__main__":
    worker(sys.argv[1], sys.argv[2])
