"""Sensing in the estimator (maglev.power, error model "adc" and the L_hat i di/dt term)
against independent calculations: the quantiser's error bounds and statistics, the Fourier
prediction of the bias of a dithered, averaged reading, the 1/sqrt(N) of oversampling,
clipping, and the inductive power of a plant with inductance.

Statistical tolerances: every estimate below is a mean over M independent values whose
standard deviation is known, so its tolerance is set at about 5 standard errors (a spurious
failure rate below 1e-6); the numbers are in each test. Round-off tolerances are bounds of
the double arithmetic (eps = 2.2e-16 per operation) scaled by the size of the terms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from tolerances import EPS, assert_close_rel, sum_ulps

from maglev import noise
from maglev.commutation import coil_currents
from maglev.dynamics import Body
from maglev.params import PAPER
from maglev.plant import Plant
from maglev.power import (
    SENSING,
    Adc,
    PowerMeter,
    adc_convert,
    adc_lsb,
    inductive_power,
    lift_power,
)

BITS, FS = 12, 10.0                 # a coarse ADC, so that an LSB (4.9 mV) is easy to see
LSB = 2 * FS / 2**BITS


def reference_gaussians(seed: int, stream: int, n: int) -> np.ndarray:
    """The ADC's input noise (unit standard deviation) written out from the documented
    generator and transform, not through ErrorStream: Box-Muller on consecutive uniforms."""
    raw = noise.generator(seed, stream).random_raw(2 * n)
    u = [(int(r) >> 11) * 2.0**-53 for r in raw]
    return np.array([math.sqrt(-2.0 * math.log(1.0 - u[2 * j])) * math.cos(2 * math.pi *
                     u[2 * j + 1]) for j in range(n)])


def held(x: float, m: int) -> np.ndarray:
    return np.full((m, 6), x)


def read_all(adc: Adc, x: np.ndarray) -> np.ndarray:
    return np.array([adc.read(row) for row in x])


# --- the quantiser --------------------------------------------------------------------------
def test_lsb_and_codes():
    assert adc_lsb(16, 25.0) == 50.0 / 65536 and adc_lsb(BITS, FS) == LSB
    x = np.random.default_rng(1).uniform(-FS, FS - LSB, 100_000)
    q = adc_convert(x, LSB, BITS)
    codes = q / LSB
    assert np.array_equal(codes, np.round(codes))                 # integer codes
    assert codes.min() >= -2**(BITS - 1) and codes.max() <= 2**(BITS - 1) - 1
    # nearest code: no other code is closer (checked with integers of the neighbours)
    for d in (-1, 1):
        # the products code LSB round by half an ulp of FS each
        assert np.all(np.abs(x - q) <= np.abs(x - (codes + d) * LSB) + EPS * FS)


def test_quantisation_error_bounded_by_half_lsb_and_uniform_without_noise():
    # values spread over the whole range: the error is uniform on [-LSB/2, LSB/2]
    x = np.random.default_rng(2).uniform(-FS, FS - LSB, 200_000)
    e = adc_convert(x, LSB, BITS) - x
    # x / LSB rounds by <= 2^-53 2^11 LSB = eps FS / 2, the product c LSB by half an ulp of
    # FS: eps FS together
    assert np.abs(e).max() <= LSB / 2 + EPS * FS
    assert np.abs(e).max() > 0.499 * LSB
    # rms of a uniform error: LSB / sqrt(12); the relative standard error of the mean square
    # is sqrt(1/180) 12 / sqrt(M) = 0.2 % for M = 2e5, of the rms half that: 0.5 % is 10 sigma
    assert np.sqrt(np.mean(e**2)) == pytest.approx(LSB / math.sqrt(12), rel=5e-3)
    assert abs(np.mean(e)) < 5 * LSB / math.sqrt(12 * len(e))


def test_quantisation_error_with_dither_is_uniform_noise():
    """Held input with 1 LSB rms noise, one conversion per sample: the reading minus the
    noisy input (the noise reconstructed independently) is the quantisation error alone."""
    seed, m, x0 = 5, 20_000, 1.2345678
    adc = Adc(BITS, FS, 1.0, 1, seed, noise.STREAMS["adc_u"], 6)
    r = read_all(adc, held(x0, m))
    n = reference_gaussians(seed, noise.STREAMS["adc_u"], 6 * m).reshape(m, 6) * LSB
    e = r - (x0 + n)
    assert np.abs(e).max() <= LSB / 2 + 2 * EPS * FS     # as above, and x0 + n rounded
    # 1.2e5 values: rms within 0.5 % (about 3.5 standard errors of a uniform's rms, with
    # the residual non-uniformity of 1 LSB gaussian dither, ~exp(-2 pi^2) = 3e-9, negligible)
    assert np.sqrt(np.mean(e**2)) == pytest.approx(LSB / math.sqrt(12), rel=5e-3)
    # and the reading's error is noise plus quantisation, variances adding
    assert np.std(r - x0) == pytest.approx(LSB * math.sqrt(1 + 1 / 12), rel=1e-2)


def fourier_bias(frac: float, sigma: float, terms: int = 200) -> float:
    """E[q(x + n)] - x in LSB for x = (code + frac) LSB and gaussian n of sigma LSB: the
    rounding error is -sum (-1)^(k+1) sin(2 pi k y) / (pi k) (the sawtooth's Fourier
    series) and E sin(2 pi k (x + n)) = sin(2 pi k x) exp(-2 pi^2 k^2 sigma^2)."""
    k = np.arange(1, terms + 1)
    return float(-np.sum((-1.0) ** (k + 1) / (np.pi * k) * np.exp(-2 * np.pi**2 * k**2 *
                                                                     sigma**2) *
                         np.sin(2 * np.pi * k * frac)))


@pytest.mark.parametrize("sigma", [0.0, 0.25, 0.5])
def test_averaging_a_held_value_helps_quantisation_only_with_dither(sigma):
    """The plant holds u and i over a control period, so N conversions see the same value:
    without noise the average keeps the whole quantisation error (-0.3 LSB here); with
    noise the bias of the average follows the Fourier prediction, which vanishes quickly
    with sigma (0.04 LSB at 0.25, 0.0023 LSB at 0.5)."""
    frac, N, m = 0.3, 64, 1000
    x0 = (123 + frac) * LSB
    adc = Adc(BITS, FS, sigma, N, 7, noise.STREAMS["adc_i"], 6)
    r = read_all(adc, held(x0, m))
    bias = (np.mean(r) - x0) / LSB
    if sigma == 0:   # every conversion the same code (the series converges too slowly here)
        assert np.all(r == 123 * LSB)
        # the mean of equal codes (pairwise sums) minus x0: ulps of the 123-LSB value
        assert_close_rel(bias, -frac, 64, 123.0, "bias without noise")
        return
    # standard error of the mean of 6 m N conversions: sqrt(sigma^2 + 1/12) / sqrt(6 m N)
    # LSB (6e-4 and 9e-4 LSB); 5 of them
    se = math.sqrt(sigma**2 + 1 / 12) / math.sqrt(6 * m * N)
    assert bias == pytest.approx(fourier_bias(frac, sigma), abs=5 * se)
    # converged: beyond 200 terms e^{-2 pi^2 k^2 sigma^2} underflows (sigma >= 0.25)
    assert fourier_bias(frac, sigma) == fourier_bias(frac, sigma, 400)
    if sigma == 0.5:
        assert abs(bias) < 0.01                  # dither: the average is nearly unbiased


def test_noise_of_the_averaged_reading_falls_as_one_over_sqrt_n():
    """2 LSB rms noise (quantisation then adds LSB^2/12 of nearly independent variance):
    the standard deviation of the average of N conversions is sqrt(4 + 1/12) LSB / sqrt N."""
    m, x0 = 3000, -2.71828
    std = {}
    for N in (1, 4, 16):
        r = read_all(Adc(BITS, FS, 2.0, N, 11, noise.STREAMS["adc_u"], 6), held(x0, m))
        std[N] = float(np.std(r))
        # 1.8e4 values: relative standard error of a std 1/sqrt(2 M) = 0.53 %; 3 % is > 5
        assert std[N] == pytest.approx(LSB * math.sqrt(4 + 1 / 12) / math.sqrt(N), rel=3e-2)
    assert std[1] / std[16] == pytest.approx(4.0, rel=4e-2)
    assert std[1] / std[4] == pytest.approx(2.0, rel=4e-2)


def test_clipping_at_full_scale():
    x = np.array([-3 * FS, -FS, -FS - LSB / 4, FS, FS - LSB, 2 * FS, 1e300, -1e300])
    q = adc_convert(x, LSB, BITS)
    assert q.tolist() == [-FS, -FS, -FS, FS - LSB, FS - LSB, FS - LSB, FS - LSB, -FS]
    # noisy readings near full scale never leave [-FS, FS - LSB]
    r = read_all(Adc(BITS, FS, 3.0, 4, 3, noise.STREAMS["adc_u"], 6), held(FS - LSB, 500))
    assert r.max() <= FS - LSB and r.min() > FS - 20 * LSB
    assert r.max() == FS - LSB                      # it does clip


def test_adc_meter_uses_both_adcs_and_the_plain_power():
    """error_model adc: P_z of the readings, with readings of an ideal fine ADC close to the
    exact power, and exactly lift_power of the Adc readings."""
    rng = np.random.default_rng(3)
    u, i = rng.uniform(-20, 20, (200, 6)), rng.uniform(-4, 4, (200, 6))
    opts = dict(adc_bits_u=14, adc_bits_i=14, adc_fs_u=25.0, adc_fs_i=5.0, adc_noise_u=0.7,
                adc_noise_i=0.7, adc_samples=3)
    pm = PowerMeter(PAPER.R, "adc", seed=4, **opts)
    au = Adc(14, 25.0, 0.7, 3, 4, noise.STREAMS["adc_u"], 6)
    ai = Adc(14, 5.0, 0.7, 3, 4, noise.STREAMS["adc_i"], 6)
    for k in range(len(u)):
        ur, ir = au.read(u[k]), ai.read(i[k])
        P = pm.measure(u[k], i[k])
        # exact by design: the meter's own sums on the same readings (not `ur @ ir`: BLAS
        # sums in another order per CPU kernel, an ulp off under OPENBLAS_CORETYPE=Prescott)
        assert tuple(map(float, P)) == lift_power(ur, ir, PAPER.R)
        assert P[0] == P[1] - P[2]
        # each reading is off by at most ~5 sigma of its noise plus LSB/2
        assert np.abs(ur - u[k]).max() < 6 * 0.7 * adc_lsb(14, 25.0)


# --- the estimator's own inductance ------------------------------------------------------------
def inductive_run(L_hat: float, inductance: float = 1.5e-3, n: int = 3000, h: float = 1e-5):
    """A plant with coil inductance under a lift ramp (0 to 1.5 m g in n steps, lift-off at
    two thirds): per sample (P_z, F_z v_z, L sum i di/dt, scale) with P_z measured by an
    error-free meter that knows R (and L_hat)."""
    plant = Plant(PAPER, Body.from_params(PAPER), np.zeros(6), inductance=inductance)
    pm = PowerMeter(PAPER.R, "none", L_hat=L_hat)
    ac = [0, 1, 2, 6, 7, 8]
    pm.measure(plant.u[ac], plant.i[ac], h)         # t = 0: the plant's initial outputs
    rows = []
    for k in range(1, n + 1):
        i_cmd = coil_currents(1.5 * PAPER.m * PAPER.g * k / n, 0.0, 0.0, 0.0, PAPER.tau,
                              PAPER.K_f0, PAPER.K2, PAPER.K3)
        i_prev = plant.i[ac].copy()
        plant.step(i_cmd, h)
        u, i = plant.u[ac], plant.i[ac]
        P_z = pm.measure(u, i, h)[0]
        FV = plant.wrench[2] * plant.mover.qd[2]
        PL = inductance * float(np.sum(i * (i - i_prev))) / h
        scale = float(np.sum(np.abs(u * i)) + PAPER.R * np.sum(i * i) + abs(PL))
        rows.append((P_z, FV, PL, scale))
    return np.array(rows)


def test_inductive_term_recovers_the_mechanical_power_exactly():
    r = inductive_run(L_hat=1.5e-3)
    P_z, FV, PL, scale = r.T
    assert FV.max() > 1e-3 and np.abs(PL).max() > 1.0      # it moves; the L term is large
    # ~30 roundings of terms up to `scale` (~100 W): 64 eps scale (~3e-12 W)
    assert np.all(np.abs(P_z - FV) <= 64 * EPS * scale)
    assert abs(P_z.mean() - FV.mean()) <= 64 * EPS * scale.max()


def test_without_the_term_the_error_is_the_inductive_power():
    r = inductive_run(L_hat=0.0)
    P_z, FV, PL, scale = r.T
    assert np.all(np.abs((P_z - FV) - PL) <= 64 * EPS * scale)
    # and it is no small error: the ramp's L i di/dt is ~1e3 times P_zmin
    assert np.abs(P_z - FV).max() > 1.0


def test_inductive_power_first_sample_and_sample_period():
    pm = PowerMeter(PAPER.R, "none", L_hat=2e-3)
    u, i0, i1 = np.full(6, 5.0), np.full(6, 1.0), np.full(6, 1.5)
    assert pm.measure(u, i0, 1e-5)[0] == 6 * (5.0 - PAPER.R)          # first sample: 0
    P = pm.measure(u, i1, 2e-5)[0]
    # 18 products summed in two orders, of the sum of |terms| (~530 W)
    terms = 6 * (5 * 1.5 + PAPER.R * 1.5**2 + 2e-3 * 1.5 * 0.5 / 2e-5)
    assert_close_rel(P, 6 * (5 * 1.5 - PAPER.R * 1.5**2 - 2e-3 * 1.5 * 0.5 / 2e-5),
                     sum_ulps(18), terms, "P_z with L_hat")
    # no period given: the meter's dt (the paper's 10 us)
    pm2 = PowerMeter(PAPER.R, "none", L_hat=2e-3)
    pm2.measure(u, i0)
    terms = 6 * (5 * 1.5 + PAPER.R * 1.5**2 + 2e-3 * 1.5 * 0.5 / 1e-5)
    assert_close_rel(pm2.measure(u, i1)[0],
                     6 * (5 * 1.5 - PAPER.R * 1.5**2 - 2e-3 * 1.5 * 0.5 / 1e-5), sum_ulps(18),
                     terms, "P_z with the meter's dt")
    # 6 equal terms summed against one product chain: 4 ulp
    assert_close_rel(inductive_power(i1, i0, 1e-5), 6 * 1.5 * 0.5 / 1e-5, 4, what="L term")


# --- parameters -------------------------------------------------------------------------------
def test_defaults_keep_the_paper_estimator():
    assert SENSING["L_hat"] == 0.0
    rng = np.random.default_rng(9)
    u, i = rng.uniform(-30, 30, (300, 6)), rng.uniform(-5, 5, (300, 6))
    a = PowerMeter(2.65, "paper", 0.001, seed=3)
    b = PowerMeter(2.65, "paper", 0.001, seed=3, **{k: v for k, v in SENSING.items()})
    for k in range(len(u)):
        assert a.measure(u[k], i[k]) == b.measure(u[k], i[k], 3e-5)


@pytest.mark.parametrize("name, value, text", [
    ("L_hat", -1e-3, "parameter L_hat = -0.001 must be a finite number >= 0"),
    ("L_hat", float("nan"), "parameter L_hat = nan must be"),
    ("adc_noise_u", -0.5, "parameter adc_noise_u = -0.5 must be a finite number >= 0"),
    ("adc_noise_i", float("inf"), "parameter adc_noise_i = inf must be"),
    ("adc_fs_u", 0.0, "parameter adc_fs_u = 0.0 must be a finite number > 0"),
    ("adc_fs_i", -5.0, "parameter adc_fs_i = -5.0 must be a finite number > 0"),
    ("dt", 0.0, "parameter dt = 0.0 must be a finite number > 0"),
    ("adc_bits_u", 0, "parameter adc_bits_u = 0 must be an integer in [1, 32]"),
    ("adc_bits_i", 33, "parameter adc_bits_i = 33 must be an integer in [1, 32]"),
    ("adc_samples", 0, "parameter adc_samples = 0 must be an integer in [1, 1024]"),
    ("adc_samples", 2000, "parameter adc_samples = 2000 must be an integer in [1, 1024]"),
    ("adc_samples", 2.5, "parameter adc_samples = 2.5 must be an integer in [1, 1024]"),
    ("adc_bits_u", float("nan"), "parameter adc_bits_u = nan must be an integer in [1, 32]"),
])
def test_bad_sensing_parameters_are_refused(name, value, text):
    with pytest.raises(ValueError) as e:
        PowerMeter(PAPER.R, "adc", **{name: value})
    assert str(e.value).startswith(text)


def test_power_noise_at_hover_follows_error_propagation():
    """The whole adc meter at the paper's hover (u = R i, v = 0): the spread of P_z equals
    the linearised propagation of the readings' errors, dP = sum (u - 2 R i) di + i du, each
    reading's error of variance (sigma^2 + 1/12) LSB^2 / N (noise plus nearly uniform
    quantisation, see above); the mean is the exact 0 W within its standard error."""
    i = coil_currents(PAPER.m * PAPER.g, 1e-3, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                      PAPER.K3)[[0, 1, 2, 6, 7, 8]]
    u = PAPER.R * i
    sigma, N, m = 1.0, 4, 4000
    pm = PowerMeter(PAPER.R, "adc", seed=2, adc_noise_u=sigma, adc_noise_i=sigma,
                    adc_samples=N)
    P = np.array([pm.measure(u, i)[0] for _ in range(m)])
    var = (sigma**2 + 1 / 12) / N
    lsb_u, lsb_i = adc_lsb(SENSING["adc_bits_u"], SENSING["adc_fs_u"]), \
        adc_lsb(SENSING["adc_bits_i"], SENSING["adc_fs_i"])
    std = math.sqrt(np.sum((u - 2 * PAPER.R * i) ** 2) * var * lsb_i**2 +
                    np.sum(i**2) * var * lsb_u**2)
    # 4000 samples: relative standard error of a std 1/sqrt(2 m) = 1.1 %; 6 % is > 5 of them
    # (the neglected second-order term du di is ~1e-7 W, 1e-4 of std)
    assert np.std(P) == pytest.approx(std, rel=6e-2)
    assert abs(np.mean(P)) < 5 * std / math.sqrt(m)
