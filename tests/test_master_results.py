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


# --- plots and metrics are observers of the finished run (cosim/finishing.py) ---------------
def test_plots_and_metrics_are_finishing_observers_before_any_final_name(
        master_scenario, tmp_path, monkeypatch):
    """The plots and the metrics are plug-ins of the `finished` stage; a further observer
    passed to run_checked_scenario sees the same run: the results file finished under its
    staged name, nothing of the run under a final name yet, and may add to the summary."""
    from cosim import api, finishing
    from cosim.observers import Observer

    mod = types.ModuleType("my_metrics2")
    mod.results = lambda res: {"rows": len(res.time)}
    monkeypatch.setitem(sys.modules, "my_metrics2", mod)
    doc = with_plots(chain(), [{"file": "y.png", "variables": ["src.y"]}])
    doc["metrics"] = "my_metrics2:results"
    ck = api.check(str(master_scenario(doc)))
    obs = finishing.observers_of(ck.scenario, tmp_path, True, False, mod.results)
    assert [type(o) for o in obs] == [finishing.Plots, finishing.Metrics]
    out = tmp_path / "o"
    seen = {}

    class Look(Observer):
        def finished(self, run):
            seen["files"] = sorted(p.name for p in out.iterdir())
            seen["metrics"] = dict(run.extra["metrics"])        # Metrics ran before
            run.extra["looked"] = True

    res = api.run_checked_scenario(ck, outdir=out, observers=[Look()])
    assert res.complete
    assert seen["files"] == [".cosim.lock", "results.incomplete.csv",
                             "results.incomplete.units.csv", "y.png.cosim-tmp"]
    assert seen["metrics"] == {"rows": 11} == res.summary["metrics"]
    s = json.loads((out / "summary.json").read_text())
    assert s["looked"] is True and s["metrics"] == {"rows": 11}
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "results.units.csv",
                                                     "summary.json", "y.png"]


def test_a_plot_that_cannot_be_drawn_is_a_warning_and_loses_no_result(
        master_scenario, tmp_path, monkeypatch, capsys):
    """A plot raising (not a write failure: that is a full disk, exit 1) leaves that plot out
    with a warning naming it; the results, the other plots and the exit code are those of a
    good run."""
    from cosim import finishing

    real = finishing.write_plots

    def broken(outdir, plots, *args):
        if plots[0].file == "bad.png":
            raise ValueError("no such style")
        return real(outdir, plots, *args)

    monkeypatch.setattr(finishing, "write_plots", broken)
    doc = with_plots(chain(), [{"file": "bad.png", "variables": ["src.y"]},
                               {"file": "y.png", "variables": ["src.y"]}])
    out = tmp_path / "o"
    assert main(["run", str(master_scenario(doc)), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "plot bad.png not drawn: ValueError: no such style" in err
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "results.units.csv",
                                                     "summary.json", "y.png"]
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] and s["files"]["plots"] == ["y.png"]
    assert "plot bad.png not drawn: ValueError: no such style" in s["warnings"]
