"""`contact` and `v_impact` change at the same sample (issue 28 item 5): the plant's contact
output is true at every sample in whose interval the mover touched the stator, both
flavours; the metrics read touchdowns as contact onsets and find each one.

Exact comparisons: the contact flags are decisions (equal by design in both flavours), and
the speeds compared are the same recorded values."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from maglev import metrics

ROOT = Path(__file__).resolve().parent.parent


def changes(v):
    v = np.asarray(v, float)
    return np.flatnonzero(v[1:] != v[:-1]) + 1


@pytest.mark.parametrize("flavour", ["python", "native"])
def test_a_bounce_shows_contact_at_its_touchdown_sample(request, flavour):
    """Dropped from 20 um with restitution 0.5: each impact flips the speed within its step,
    so the mover is airborne at the sample's end; contact is still true there, where
    v_impact records the impact, and false in between."""
    from helpers import Host

    h = Host(request.getfixturevalue(f"{flavour}_fmus")["MaglevPlanarMotor"], flavour)
    h.init(amp_err=0.0, z0=20e-6, restitution=0.5)
    vr = [h.vr["contact"].valueReference]
    contact, v_imp = [], []
    for _ in range(600):
        h.run(1)
        contact.append(h.fmu.getBoolean(vr)[0])
        v_imp.append(h.get("v_impact"))
    if flavour == "native":
        h.fmu.freeInstance()
    hits = changes([0.0] + v_imp) - 1
    assert len(hits) >= 3                         # several bounces
    assert all(contact[k] for k in hits)
    assert not contact[hits[0] + 1] and not contact[hits[0] - 1]    # airborne around it
    assert list(metrics.touchdowns([False] + contact) - 1) == list(hits)


def test_the_paper_landings_touchdowns_are_contact_onsets(native_fmus, tmp_path):
    """The paper run touches down twice (at 0.94796 s, lifted again by the still-running z_cf
    current, and after the cut-off): both are contact onsets with their v_impact; the landing
    metric's touchdown speed is the last one's."""
    res = subprocess.run(
        [sys.executable, "-m", "cosim.cli", "run",
         str(ROOT / "scenarios" / "paper_takeoff_hover_landing.json"),
         "--fmu-dir", str(native_fmus["MaglevPlanarMotor"].parent), "--no-plots", "-q",
         "-o", str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    with open(tmp_path / "paper_takeoff_hover_landing.csv", newline="") as f:
        rows = list(csv.reader(f))
    col = {n: np.array([float(r[j]) for r in rows[1:]]) for j, n in enumerate(rows[0])}
    on = metrics.touchdowns(col["plant.contact"])
    assert list(on) == list(changes(col["plant.v_impact"]))
    assert [round(float(col["time"][k]), 5) for k in on] == [0.94796, 0.95223]
    ld = metrics.landing(col["time"], col["plant.z"], col["controller.mode"],
                         col["plant.v_impact"], col["plant.contact"])
    assert ld.touchdown_speed == col["plant.v_impact"][on[-1]] == col["plant.v_impact"][-1]
