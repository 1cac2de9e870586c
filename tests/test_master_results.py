"""A run a user reads at a glance: the scenario's metrics function printed and kept in
summary.json, and plots in engineering units (display unit and scale, named ticks, zoom
panels), with the checks that keep them honest."""

from __future__ import annotations

import json
import sys
import types

import pytest
from helpers import chain

from cosim.cli import main


def with_plots(doc, plots):
    doc["outputs"]["plots"] = plots
    return doc


def test_plot_series_units_ticks_and_zoom(master_scenario, tmp_path):
    doc = with_plots(chain(), [
        {"file": "y.png", "variables": [{"variable": "src.y", "unit": "mm", "label": "ramp"},
                                        {"variable": "g.y", "scale": 2.0, "unit": "2 m"}],
         "zoom": [{"start": 0.2, "stop": 0.5, "title": "middle"}]},
        {"file": "flag.png", "variables": ["g.flag"], "ticks": {"0": "off", "1": "on"}}])
    out = tmp_path / "o"
    assert main(["run", str(master_scenario(doc)), "-o", str(out), "-q"]) == 0
    assert (out / "y.png").stat().st_size > 10_000 and (out / "flag.png").is_file()
    from cosim.api import check

    ck = check(master_scenario(doc))
    s0, s1 = ck.scenario.plots[0].series
    assert s0.scale == 1000.0 and s1.scale == 2.0       # m -> mm from the prefix


@pytest.mark.parametrize("series, text", [
    ({"variable": "src.y", "unit": "ft"}, "display unit 'ft' is not an SI prefix of the "
                                           "variable's unit 'm': give a scale"),
    ({"variable": "src.y", "scale": 0.0}, "scale 0.0 must be a finite non-zero number"),
])
def test_bad_display_units_are_refused(master_scenario, capsys, series, text):
    doc = with_plots(chain(), [{"file": "y.png", "variables": [series]}])
    assert main(["check", str(master_scenario(doc)), "--no-init"]) == 2
    assert text in capsys.readouterr().err


def test_a_zoom_outside_the_run_is_a_warning(master_scenario, capsys):
    doc = with_plots(chain(), [{"file": "y.png", "variables": ["src.y"],
                                "zoom": [{"start": 0.5, "stop": 5.0}]}])
    assert main(["check", str(master_scenario(doc)), "--no-init", "-q"]) == 0
    assert "zoom window 0.5 .. 5.0 s must lie inside the run" in capsys.readouterr().err


def test_the_scenario_metrics_are_printed_and_kept(master_scenario, tmp_path, capsys,
                                                   monkeypatch):
    mod = types.ModuleType("my_metrics")
    mod.results = lambda res: {"last y [mm]": float(res["src.y"][-1]) * 1e3, "ok": True,
                               "pair": [1.0, 2.5]}
    mod.broken = lambda res: 1 / 0
    monkeypatch.setitem(sys.modules, "my_metrics", mod)
    doc = chain()
    doc["metrics"] = "my_metrics:results"
    out = tmp_path / "o"
    assert main(["run", str(master_scenario(doc)), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "  last y [mm]: 2.1e+04" in printed and "  ok: True" in printed
    assert "  pair: 1 / 2.5" in printed
    s = json.loads((out / "summary.json").read_text())
    assert s["metrics"] == {"last y [mm]": 21000.0, "ok": True, "pair": [1.0, 2.5]}
    doc["metrics"] = "my_metrics:broken"
    assert main(["run", str(master_scenario(doc)), "-o", str(out), "-q"]) == 0   # run is good
    s = json.loads((out / "summary.json").read_text())
    assert "ZeroDivisionError" in s["metrics"]["error"]


def test_a_metrics_function_that_cannot_be_found_is_bad_input(master_scenario, tmp_path,
                                                               capsys):
    doc = chain()
    doc["metrics"] = "no_such_module_here:results"
    assert main(["run", str(master_scenario(doc)), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "$.metrics: metrics 'no_such_module_here:results': cannot import" in err
    assert not (tmp_path / "o" / "results.incomplete.csv").exists()     # nothing stepped
