"""Trajectory metrics on signals whose answers are known."""

import math

import numpy as np
import pytest

from maglev import metrics


def test_oscillation_frequency_of_a_sine():
    # 0.5 % measurement noise biases the recursion by ~0.1 % at w Delta ~ 0.2 rad
    rng = np.random.default_rng(0)
    t = np.arange(0, 0.8, 1e-5)
    for f in (5.0, 6.64, 9.1):
        z = 1e-3 + 1e-6 * np.sin(2 * math.pi * f * t + 0.7) + rng.normal(0, 5e-9, t.size)
        assert metrics.oscillation_frequency(t, z) == pytest.approx(f, rel=5e-3)


def test_oscillation_frequency_of_a_noise_driven_oscillator():
    # x'' = -w^2 x + white force noise, integrated exactly per step (rotation + kick):
    # amplitude and phase wander, the estimate stays within a few %
    rng = np.random.default_rng(1)
    f, h = 6.64, 1e-5
    w = 2 * math.pi * f
    c, s = math.cos(w * h), math.sin(w * h)
    x, v = 2e-7, 0.0
    zs = np.empty(80000)
    for k in range(zs.size):
        x, v = c * x + s * v / w, -w * s * x + c * v
        v += rng.normal(0, 3e-7)
        zs[k] = x
    t = h * np.arange(zs.size)
    assert metrics.oscillation_frequency(t, zs) == pytest.approx(f, rel=0.05)


def test_hover_and_landing_metrics():
    t = np.arange(0, 1.0, 1e-3)
    mode = np.zeros_like(t)
    mode[(t > 0) & (t < 0.1)] = 1
    mode[(t >= 0.1) & (t < 0.8)] = 2
    mode[(t >= 0.8) & (t < 0.9)] = 3
    z = np.where(mode == 2, 1e-3 + 2e-6 * np.sin(2 * math.pi * 6.5 * (t - 0.1)), 0.0)
    z[(t > 0.09) & (t < 0.1)] = 0.99e-3
    z[np.argmax(t >= 0.9) - 1] = 1.5e-6        # the mover's height when the current is cut
    v_imp = np.full_like(t, 5e-3)
    h = metrics.hover(t, z, mode, 1e-3)
    # the switch seen at 0.100 was decided one sample earlier, with z = 0.99 mm
    assert h.switch_time == pytest.approx(0.099) and h.switch_height == pytest.approx(0.99e-3)
    assert h.ripple_high == pytest.approx(2e-6, rel=1e-3)
    assert h.ripple_low == pytest.approx(-2e-6, rel=1e-3)
    assert h.frequency == pytest.approx(6.5, rel=1e-2)
    ld = metrics.landing(t, z, mode, v_imp)
    assert ld.fall_height == 1.5e-6 and ld.touchdown_speed == 5e-3


def test_free_oscillation_counts_and_times_peaks():
    t = np.arange(0, 1.0, 1e-5)
    period = 0.1508
    z = 1e-3 * (1 - np.cos(2 * math.pi * t / period))
    osc = metrics.free_oscillation(t, z, min_height=1e-3)
    assert osc.peaks == 7                          # peaks at (n + 1/2) period < 1 s
    assert osc.period == pytest.approx(period, rel=1e-6)
    assert osc.peak_height == pytest.approx(2e-3, rel=1e-9)


def test_missing_phases_are_reported():
    t = np.arange(10.0)
    with pytest.raises(ValueError, match="never switches from rising to hovering"):
        metrics.hover(t, np.zeros(10), np.ones(10), 1e-3)
    with pytest.raises(ValueError, match="never switches from descending to landed"):
        metrics.landing(t, np.zeros(10), np.ones(10) * 3, np.zeros(10))
