"""The plant-realism study (validation/robustness.py): the physical axes convert to the FMU
parameters as documented, a factor runs end to end through `cosim sweep` and its report is
built from what the sweep stored."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tolerances import assert_close_rel

from maglev.params import PAPER
from validation import robustness as rb


def _point(x, successes, n=100):
    e = np.array([])
    return rb.Point(x, n, 0, successes, n, e, e, e, 1.0, 1.0)


def test_axes_convert_to_the_fmu_parameters():
    r_hat = rb.BY_NAME["r_hat"]
    for dT, value in r_hat.points:
        assert value == PAPER.R * (1 + 3.93e-3 * dT)
        assert r_hat.x_of(repr(value)) == dT
    k_f = rb.BY_NAME["k_f"]
    # a 1 K warmer magnet weakens the force constant by 0.12 % (NdFeB)
    # K_f0 (1 + beta) divided by K_f0: a product and a division
    assert_close_rel(dict(k_f.points)[1.0] / PAPER.K_f0, 1 - 1.2e-3, 2, what="k_f at +1 K")
    assert rb.BY_NAME["thermal"].x_of("true") == 1.0
    assert rb.BY_NAME["turns"].x_of("bars") == 0.0


def test_tolerated_range_stops_at_the_first_failing_point():
    pts = [_point(-1, 10), _point(-0.1, 96), _point(0, 100), _point(0.1, 94), _point(1, 100)]
    assert rb.tolerated(pts, -1) == 0.1
    assert rb.tolerated(pts, +1) == 0.0      # 0.1 fails, so 1 does not count


def test_per_point_sweeps_carry_the_factor_and_point_settings(tmp_path):
    f = rb.BY_NAME["adc"]
    sweeps = f.sweeps(tmp_path)
    assert [x for _, x, _ in sweeps] == [float(b) for b in rb.ADC_BITS]
    folder, _, sets = sweeps[0]
    assert folder == tmp_path / "adc" / "p0"
    assert sets["estimator.error_model"] == "adc" and sets["estimator.adc_bits_u"] == 12
    argv = rb.sweep_argv(f, 3, folder, sets, tmp_path, 1)
    assert argv[argv.index("--seeds") + 1] == "3"
    assert "estimator.adc_bits_i=12" in argv and "--vary" not in argv


def test_each_controller_gets_its_own_scenario_seeds_and_settings(tmp_path):
    """The full-fidelity point: the plant options for both controllers, the estimator's ADC
    for the paper strategy only (ObserverController has no estimator instance), the
    observer's own ADC and attitude loops; each controller's scenario and seed parameters."""
    f = rb.BY_NAME["full_fidelity"]
    (paper_dir, _, paper), = f.sweeps(tmp_path, "paper")
    (obs_dir, _, obs), = f.sweeps(tmp_path, "observer")
    assert paper_dir == tmp_path / "full_fidelity" / "p0"
    assert obs_dir == tmp_path / "observer" / "full_fidelity" / "p0"
    for sets in (paper, obs):
        assert sets["plant.field_model"] == "halbach" and sets["plant.halbach_order"] == 32
        assert sets["plant.coil_model"] == "turns" and sets["plant.amplifier"] == "current_loop"
        assert sets["plant.free_roll"] and sets["plant.free_pitch"] and sets["plant.com_z"] > 0
        assert sets["plant.thermal"] and sets["plant.M_units"]
    assert paper["estimator.error_model"] == "adc" and paper["estimator.adc_bits_u"] == 16
    assert not any(k.startswith("estimator.") for k in obs)
    # its attitude loops do not hold the current-loop plant (docs/observer.md): off there
    assert obs["controller.adc_bits"] == 16 and obs["controller.attitude"] is False
    (_, _, com), _ = rb.BY_NAME["com_full"].sweeps(tmp_path, "observer")
    assert com["controller.attitude"] is True and com["plant.free_pitch"]
    argv = rb.sweep_argv(f, 2, obs_dir, obs, tmp_path, 2, "observer")
    assert argv[1] == str(rb.OBSERVER.scenario)
    assert argv[argv.index("--metrics") + 1] == rb.OBSERVER.metrics
    assert [argv[i + 1] for i, a in enumerate(argv) if a == "--seed-param"] == [
        "plant.seed", "controller.seed"]
    # the superseded factors are not run by default, and each has its successor
    assert all(rb.BY_NAME[f.superseded_by] for f in rb.FACTORS if f.superseded_by)
    assert {old for old, _ in rb.COMPARISONS} <= set(rb.BY_NAME)


def test_a_factor_runs_and_reports(native_fmus, tmp_path):
    """Two points of the resistance factor, two seeds each, on the short paper scenario with
    the native FMUs: the table holds 2 cases per point and the R̂ = R point lands softly."""
    f = rb.Factor("r_hat_mini", "R̂ off", "R̂ error [K of copper]", "estimator.R_hat",
                  ((0.0, rb._rhat(0.0)), (1.0, rb._rhat(1.0))), scenario=rb.SHORT)
    fmu_dir = Path(next(iter(native_fmus.values()))).parent
    assert rb.run_factor(f, 2, tmp_path, fmu_dir, 1) == 0
    pts = rb.points_of(f, tmp_path)
    assert [(p.x, p.n, p.failed) for p in pts] == [(0.0, 2, 0), (1.0, 2, 0)]
    assert pts[0].landed == 2 and np.all(pts[0].touchdown < rb.SOFT)
    # 1 K of copper: P_z never falls below P_zmin, both switches at the window's end
    assert pts[1].hover_zero_power == 0.0 and pts[0].hover_zero_power == 1.0
    head, text = rb.report([f], tmp_path, tmp_path / "docs" / "robustness.md", 2)
    assert f"- R̂ error [K of copper]: 0: {pts[0].successes}/2, 1: {pts[1].successes}/2" in head
    assert (tmp_path / "docs" / "img" / "robustness_r_hat_mini.png").stat().st_size > 0
    assert text.count("| 2 | 0 |") == 2          # cases and failed of both rows


def test_checks_compare_one_setting_and_stay_out_of_the_headline(tmp_path):
    """The per-coil checks vary only plant.amp_err_per_coil: with rotations free on
    com_full's plant at 0 mm, and on the paper's plant. They are not run by default and their
    stored points make a report section but no headline line."""
    com0 = rb.BY_NAME["com_full"].sweeps(tmp_path)[0][2]
    free, held = rb.BY_NAME["per_coil"], rb.BY_NAME["per_coil_held"]
    assert {**free.sets, "plant.amp_err_per_coil": True} == com0
    assert held.sets == {} and free.param == held.param == "plant.amp_err_per_coil"
    assert [x for x, _ in free.points] == [0.0, 1.0] and free.x_of("true") == 1.0
    folder = free.folder(tmp_path)
    folder.mkdir(parents=True)
    cols = ("status,success,plant.amp_err_per_coil,landed,touchdown_speed,hover_mean,ripple,"
            "hover_by_zero_power,landing_by_zero_power,error,wall_time_s")
    rows = [f"ok,true,{v},true,0.004,1e-7,2e-6,true,false,,1.5" for v in ("false", "true")]
    (folder / "results.csv").write_text("\n".join([cols, *rows]) + "\n")
    head, text = rb.report([free], tmp_path, tmp_path / "docs" / "robustness.md", 1)
    assert free.axis not in head
    assert "A check, not a factor of the study" in text and text.count("| 1 | 0 | 1/1") == 2
    assert free not in rb.DEFAULT and held not in rb.DEFAULT
    assert rb.BY_NAME["com_full"] in rb.DEFAULT


def test_headline_says_when_a_point_stopped_short():
    f = rb.BY_NAME["full_fidelity"]
    full = rb.headline([(f, [_point(1.0, 0)])], 100)
    cut = rb.headline([(f, [_point(1.0, 0, n=3)])], 100)
    assert full.startswith("Seeds per point: 100; success")
    assert cut.startswith("Seeds per point: 100 (a point whose count shows fewer stopped there)")
    assert "- full fidelity: 1: 0/3" in cut
