"""The paper run's plots, read off the figures cosim.plots draws (matplotlib artists, not
images): reference lines and bands where the scenario puts them, markers at the times the
recording gives independently, the hover zoom as z - z_ce in µm, the touchdown zoom in ms,
named modes, coil currents and F_z_cmd, a caption with the seeds and the command line's
changes; and the plot section's errors, each naming its JSON path.

Positions compare exactly where plots.py and the test do the same float operations (a
parameter times a unit scale); times computed by another route (the recording's columns
with numpy) compare within 1e-12 s (a few ulps of times below 1 s, condition number 1)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from cosim.api import check, run_checked_scenario
from cosim.errors import BadInput
from cosim.plots import figure, plot_progress, write_plots

PAPER = Path(__file__).resolve().parent.parent / "scenarios" / "paper_takeoff_hover_landing.json"
TIME_TOL = 1e-12


def paper_doc(native_fmus) -> dict:
    doc = json.loads(PAPER.read_text())
    for f in doc["fmus"].values():
        f["path"] = str(native_fmus[Path(f["path"]).stem])
    return doc


@pytest.fixture(scope="module")
def paper(native_fmus, tmp_path_factory):
    """The paper run (native FMUs, --set controller.P_zmin=0.002 to see a change named) and
    its figures by file name."""
    folder = tmp_path_factory.mktemp("paper")
    scenario = folder / PAPER.name
    scenario.write_text(json.dumps(paper_doc(native_fmus)))
    ck = check(str(scenario), sets={"controller.P_zmin": 0.002})
    res = run_checked_scenario(ck, outdir=folder / "out", plots=False)
    assert res.complete
    figs = {p.file: figure(p, res.recording) for p in ck.scenario.plots}
    return res, figs


def column(res, name: str) -> np.ndarray:
    return res.recording.column(res.columns.index(name))


def changes_to(res, name: str, values) -> np.ndarray:
    """Rows where the column changes to one of values (numpy on the whole column)."""
    v = column(res, name)
    k = np.nonzero(v[1:] != v[:-1])[0] + 1
    return k[np.isin(v[k], values)]


def markers(ax, name: str) -> list[float]:
    return [ln.get_xdata()[0] for ln in ax.lines if ln.get_label() == name]


def hlines(ax, label: str) -> list[float]:
    return [ln.get_ydata()[0] for ln in ax.lines if ln.get_label() == label]


def band(ax, label: str) -> tuple[float, float]:
    (patch,) = [p for p in ax.patches if p.get_label() == label]
    assert isinstance(patch, Rectangle)
    y = [patch.get_y(), patch.get_y() + patch.get_height()]
    return min(y), max(y)


def legend(fig) -> list[str]:
    return [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_every_plot_names_the_seeds_and_the_changed_parameter(paper):
    _, figs = paper
    assert set(figs) == {"height.png", "speed.png", "power.png", "mode.png", "currents.png",
                         "force.png"}
    for fig in figs.values():
        caption = fig.get_suptitle()
        assert caption.startswith("paper_takeoff_hover_landing.json")
        assert "plant.seed=1, estimator.seed=2" in caption
        assert caption.endswith("changed: controller.P_zmin=0.002")


def test_height_shows_z_ce_its_band_and_the_hover_zoom_as_z_minus_z_ce_in_um(paper):
    res, figs = paper
    whole, hover, switch, touchdown = figs["height.png"].axes
    assert whole.get_ylabel() == "z [mm]" and hlines(whole, "z_ce") == [0.001 * 1e3]
    assert band(whole, "z_ce ± 5 µm") == ((0.001 - 5e-6) * 1e3, (0.001 + 5e-6) * 1e3)
    # the hover zoom: display = 1e6 * (z - z_ce): z_ce at 0, the band at +-5 µm
    assert hover.get_ylabel() == "z - z_ce [µm]" and hlines(hover, "z_ce") == [0.0]
    low, high = band(hover, "z_ce ± 5 µm")
    assert low == pytest.approx(-5.0, rel=1e-9) and high == pytest.approx(5.0, rel=1e-9)
    (line,) = [ln for ln in hover.lines if ln.get_label() == "_series"]
    z = column(res, "plant.z")
    t = res.time
    hov = (t >= 0.08) & (t <= 0.875)
    x, y = line.get_xdata(), line.get_ydata()
    # every drawn point is a sample's z - z_ce in µm (the same subtraction, then 1e6 against
    # 1 / 1e-6: a few ulps), and the hover's lowest sample is among them
    rows = np.searchsorted(t, x)
    assert np.array_equal(t[rows], x)
    assert np.allclose(y, 1e6 * (z[rows] - 0.001), rtol=1e-12, atol=0)
    assert y.min() == pytest.approx(1e6 * (z[hov].min() - 0.001), rel=1e-12)
    # z_ce at 1000 µm is left out of the touchdown zoom's range (it would flatten the fall)
    assert touchdown.get_ylim()[1] < 100 and touchdown.get_xlabel() == "time [ms]"
    assert touchdown.get_xlim() == (0.94 * 1e3, 0.96 * 1e3)
    assert switch.get_xlabel() == "time [ms]" and whole.get_xlabel() == "time [s]"


def test_markers_sit_where_the_recording_says(paper):
    res, figs = paper
    t = res.time
    m = res.summary["metrics"]
    whole = figs["height.png"].axes[0]
    (hover,) = markers(whole, "hover switch")
    assert hover == t[changes_to(res, "controller.mode", [2])][0]
    assert abs(hover - m["hover switch at [s]"]) < 2e-5     # the metric: one sample apart
    (landing,) = markers(whole, "landing switch")
    assert abs(landing - m["landing switch at [s]"]) < 2e-5
    # the scenario's event (levitate is a command input, set by it, not recorded)
    assert markers(whole, "levitate release") == [0.8753]
    contacts = t[changes_to(res, "plant.contact", [1])]
    assert len(contacts) == 2 and markers(whole, "contact") == list(contacts)
    # the windows of the rise and of the landing: mode change + t_run -+ dT
    k = changes_to(res, "controller.mode", [1, 3])
    t_run, dT = column(res, "controller.t_run")[k], column(res, "controller.dT")[k]
    assert np.allclose(markers(whole, "window opens"), t[k] + t_run - dT, rtol=0, atol=TIME_TOL)
    assert np.allclose(markers(whole, "window ends"), t[k] + t_run + dT, rtol=0, atol=TIME_TOL)
    # a zoom draws only its window's markers, on its time axis (ms)
    touchdown = figs["height.png"].axes[3]
    assert markers(touchdown, "contact") == [c * 1e3 for c in contacts]
    assert markers(touchdown, "hover switch") == []
    assert "hover switch" in legend(figs["height.png"])


def test_speed_power_and_mode_reference_lines_and_names(paper):
    _, figs = paper
    speed = figs["speed.png"].axes
    assert hlines(speed[0], "-10 mm/s: soft touchdown limit") == [-0.01 * 1e3]
    assert speed[1].get_xlabel() == "time [ms]"
    power = figs["power.png"].axes
    p_zmin = 0.002                         # the --set value, in W, then in mW in the zooms
    assert hlines(power[0], "P_zmin") == [p_zmin]
    assert hlines(power[1], "P_zmin") == [1e3 * p_zmin]
    assert band(power[1], "|P_z| <= P_zmin") == (1e3 * -p_zmin, 1e3 * p_zmin)
    assert power[1].get_ylim() == (1e3 * -0.005, 1e3 * 0.03) and power[1].get_ylabel() == "P_z [mW]"
    mode = figs["mode.png"]
    names = legend(mode)
    assert {"landed", "rising", "hovering", "descending"} <= set(names)
    assert "controller.mode" not in " ".join(names)
    assert [t.get_text() for t in mode.axes[0].get_yticklabels()] == \
        ["landed", "rising", "hovering", "descending"]


def test_coil_currents_and_the_force_command_are_plotted(paper):
    res, figs = paper
    cur = figs["currents.png"].axes[0]
    assert cur.get_ylabel() == "i [A]"
    assert [t for t in legend(figs["currents.png"]) if t.startswith("i_")] == \
        ["i_A1 = i_C1 [A]", "i_A2 = i_C2 [A]", "i_A3 = i_C3 [A]"]
    force = figs["force.png"]
    assert legend(force)[:2] == ["F_z_cmd [N]", "F_z (plant) [N]"]
    drawn = [ln for ln in force.axes[0].lines if ln.get_label() == "F_z_cmd [N]"][0]
    assert drawn.get_ydata().max() == column(res, "controller.F_z_cmd").max()


def test_progress_line_and_the_written_files(paper, tmp_path, capsys):
    res, _ = paper
    plots = res.checked.scenario.plots
    bar = plot_progress(len(plots), True)
    names = write_plots(tmp_path, plots, res.recording, True, bar)
    bar.close()
    assert names == [p.file for p in plots]
    err = capsys.readouterr().err
    assert f"plots: 0/{len(plots)}" in err and f"plots: {len(plots)}/{len(plots)}" in err
    assert all(isinstance(ln, Line2D) for ln in figure(plots[0], res.recording).axes[0].lines)


@pytest.mark.parametrize("edit, where, words", [
    (lambda o: o["plots"][0]["markers"].append("hover swich"), "$.outputs.plots[0].markers[6]",
     "unknown plot event 'hover swich'"),
    (lambda o: o["plots"][0]["lines"].append({"value": "plant.z"}),
     "$.outputs.plots[0].lines[1].value", "must be a parameter or constant"),
    (lambda o: o["plots"][0]["zoom"][0].update(time_unit="h"),
     "$.outputs.plots[0].zoom[0].time_unit", "not an SI prefix of s"),
    (lambda o: o["plots"][0]["zoom"][0].update(unit="N"),
     "$.outputs.plots[0].zoom[0].unit", "not an SI prefix of the variable's unit 'm'"),
    (lambda o: o["plot_events"][1].update(variable="controller.mod"),
     "$.outputs.plot_events[1].variable", "unknown variable 'mod'"),
    (lambda o: o["plot_events"].append(dict(o["plot_events"][0])),
     "$.outputs.plot_events[6].name", "also defined at $.outputs.plot_events[0]"),
    (lambda o: o["plot_parameters"].append("controller.P_zmni"),
     "$.outputs.plot_parameters[2]", "closest names: P_zmin"),
    (lambda o: o["plots"][0]["zoom"][0].update(ylim=[1, 0]),
     "$.outputs.plots[0].zoom[0].ylim", "low < high"),
    (lambda o: o["plots"][2]["bands"][0].update(half_width=-1e-3),
     "$.outputs.plots[2].bands[0].half_width", "must be > 0"),
])
def test_bad_plot_sections_name_their_json_path(native_fmus, edit, where, words):
    doc = paper_doc(native_fmus)
    edit(doc["outputs"])
    with pytest.raises(BadInput) as e:
        check(doc, base_dir=PAPER.parent)
    issues = [i for i in e.value.issues if i.json_path == where]
    assert issues and words in issues[0].message, [i.format() for i in e.value.issues]


def test_an_event_marker_without_its_event_is_a_warning(native_fmus):
    """A variant without the timed landing command (levitate fed otherwise) still runs."""
    doc = paper_doc(native_fmus)
    del doc["events"][1]
    ck = check(doc, base_dir=PAPER.parent)
    (w,) = [w for w in ck.warnings if w.json_path == "$.outputs.plot_events[0].event"]
    assert "no timed event ($.events) sets controller.levitate to False: no marker" in w.message
    assert [e.times for e in ck.scenario.plots[0].marker_events][:1] == [[]]


def test_the_schema_refuses_unknown_plot_keys_with_their_path(native_fmus):
    doc = paper_doc(native_fmus)
    doc["outputs"]["plots"][0]["bands"][0]["width"] = 1e-6
    with pytest.raises(BadInput) as e:
        check(doc, base_dir=PAPER.parent)
    assert any("bands" in (i.json_path or "") and "width" in i.message
               for i in e.value.issues), [i.format() for i in e.value.issues]


def test_a_swapped_in_fmu_without_a_decorations_variable_gets_the_plot_without_it(native_fmus):
    """--fmu controller=DesiredGapController.fmu: no dT (window markers) and no P_zmin
    (power's line and band); the plots go without them, with a warning naming each."""
    doc = paper_doc(native_fmus)
    for name in ("P_zmin", "dT_frac"):
        del doc["fmus"]["controller"]["parameters"][name]
    ck = check(doc, base_dir=PAPER.parent,
               fmus={"controller": native_fmus["DesiredGapController"]})
    warned = {w.json_path for w in ck.warnings if "the plot goes without it" in w.message}
    assert warned == {"$.outputs.plot_events[1].after[1].variable",
                      "$.outputs.plot_events[2].after[1].variable",
                      "$.outputs.plots[2].lines[0].value",
                      "$.outputs.plots[2].bands[0].half_width"}
    height = ck.scenario.plots[0]
    assert [e.name for e in height.marker_events] == \
        ["levitate release", "hover switch", "landing switch", "contact"]
