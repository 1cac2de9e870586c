"""The shipped paper scenario, run as a user runs it: its results printed (landed, touchdown
speed, hover, both switches and how each happened) and plotted in mm, mm/s and named modes."""

from __future__ import annotations

import json
from pathlib import Path

from cosim.cli import main

PAPER = Path(__file__).resolve().parent.parent / "scenarios" / "paper_takeoff_hover_landing.json"


def test_paper_run_prints_and_keeps_its_results(native_fmus, tmp_path, capsys):
    folder = next(iter(native_fmus.values())).parent
    out = tmp_path / "out"
    assert main(["run", str(PAPER), "--fmu-dir", str(folder), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    m = json.loads((out / "summary.json").read_text())["metrics"]
    assert m["landed"] is True and 0 < m["touchdown speed [mm/s]"] < 10
    assert abs(m["hover mean - z_ce [um]"]) < 5
    low, high = m["hover ripple low / high [um]"]
    assert -5 < low < 0 < high < 5
    # the paper's story: the rise ends at zero power, the landing at the window's end
    assert m["hover switch by"] == "zero power" and m["landing switch by"] == "window end"
    assert 0.07 < m["hover switch at [s]"] < 0.08 and 0.94 < m["landing switch at [s]"] < 0.96
    for key in ("landed: True", "touchdown speed [mm/s]: ", "hover switch by: zero power"):
        assert key in printed
    for png in ("height.png", "speed.png", "power.png", "mode.png"):
        assert (out / png).stat().st_size > 10_000
