"""validation.sweep_metrics: the paper metrics of one run, from synthetic trajectories."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from validation import sweep_metrics


class FakeResult:
    """What the metrics read of a cosim.api.RunResult, in blocks of 64 rows: the trajectories
    below span several."""

    def __init__(self, t, cols, z_ce=1e-3):
        self.time = t
        self.cols = cols
        doc = {"fmus": {"controller": {"parameters": {"z_ce": z_ce}}}}
        self.checked = SimpleNamespace(scenario=SimpleNamespace(doc=doc))

    def __getitem__(self, name):
        return self.cols[name]

    def __contains__(self, name):
        return name in self.cols

    def blocks(self, names, rows=64):
        for a in range(0, len(self.time), rows):
            yield self.time[a:a + rows], {n: self.cols[n][a:a + rows] for n in names}


def trajectory(land=True):
    t = np.arange(400) * 1e-3
    mode = np.r_[np.ones(100), 2 * np.ones(200), 3 * np.ones(80), np.zeros(20)]
    z = np.r_[np.linspace(0, 1e-3, 100), 1e-3 + 1e-6 * np.sin(np.arange(200) * 0.05),
              np.linspace(1e-3, 2e-6, 80), np.zeros(20)]
    v = np.r_[np.zeros(399), 4e-3]
    if not land:
        mode[380:] = 3
        z[380:] = 1e-6
    return t, {"plant.z": z, "controller.mode": mode, "plant.v_impact": v}


def test_paper_metrics_of_a_landing():
    t, cols = trajectory()
    m = sweep_metrics.paper(FakeResult(t, cols))
    assert m["landed"] is True
    assert m["touchdown_speed"] == 4e-3
    assert m["fall_height"] == pytest.approx(2e-6)
    assert m["switch_dz"] == 0.0      # exact: linspace ends on its stop, z[99] = z_ce
    assert m["ripple_high"] == pytest.approx(1e-6, rel=1e-3)
    assert m["ripple"] == max(abs(m["ripple_low"]), m["ripple_high"])


def test_no_landing_gives_nan_touchdown_and_landed_false():
    t, cols = trajectory(land=False)
    m = sweep_metrics.paper(FakeResult(t, cols))
    assert m["landed"] is False and math.isnan(m["touchdown_speed"])
    assert not math.isnan(m["ripple"])


def test_paper_sidecar_defaults():
    from cosim.commands.sweep import sidecar_of
    from validation.runs import SCENARIOS

    doc, path = sidecar_of(SCENARIOS / "paper_short_sweep.json")
    assert path is not None and doc["metrics"] == "validation.sweep_metrics:paper"
    assert doc["seed_params"] == ["plant.seed", "estimator.seed"]
