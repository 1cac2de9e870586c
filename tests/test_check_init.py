"""`cosim check` instantiates and initialises the FMUs, so that an FMU refusing a parameter
says so there, once, in its own words (both flavours); `--no-init` skips it."""

from __future__ import annotations

import pytest

from cosim.cli import main

PAPER = "scenarios/paper_takeoff_hover_landing.json"


@pytest.mark.parametrize("flavour", ["python", "native"])
@pytest.mark.parametrize("setting, text", [
    ("controller.P_zmin=0.5", "controller: fmi2ExitInitializationMode returned Error: "
     "FalseGapController: condition 4 (P_zmin < P_zmax / 10) violated"),
    ("plant.m=-1", "plant: fmi2ExitInitializationMode returned Error: MaglevPlanarMotor: "
     "parameter m = -1.0 must be > 0"),
])
def test_check_shows_a_refused_parameter_once(request, capsys, flavour, setting, text):
    folder = next(iter(request.getfixturevalue(f"{flavour}_fmus").values())).parent
    args = ["check", PAPER, "--fmu-dir", str(folder), "--set", setting, "-q"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count(text) == 1, err
    assert "Fatal py exception" not in err and "WARNING" not in err
    assert main([*args, "--no-init"]) == 0


def test_run_reports_the_refusal_once(python_fmus, capsys, tmp_path):
    folder = next(iter(python_fmus.values())).parent
    assert main(["run", PAPER, "--fmu-dir", str(folder), "--set", "controller.P_zmin=0.5",
                 "-o", str(tmp_path), "-q"]) == 1
    err = capsys.readouterr().err
    assert err.count("condition 4 (P_zmin < P_zmax / 10) violated") == 1, err
    assert "(Python ValueError in exitInitializationMode)" in err
