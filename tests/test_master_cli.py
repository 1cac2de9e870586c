"""The cosim CLI: help, info, build dispatch, exit codes."""

from __future__ import annotations

import json

import pytest

from cosim.cli import main


@pytest.mark.parametrize("cmd", [[], ["run"], ["check"], ["info"], ["build"], ["validate"]])
def test_help_for_every_command(capsys, cmd):
    with pytest.raises(SystemExit) as ei:
        main([*cmd, "--help"])
    assert ei.value.code == 0
    out = capsys.readouterr().out
    assert "exit codes: 0 ok, 1 run failed" in out


def test_run_help_lists_every_option(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = capsys.readouterr().out
    for opt in ["-o OUTDIR", "--set INST.VAR=VALUE", "--fmu INST=PATH.fmu", "--stop-time T",
                "--step H", "--algorithm {gauss-seidel,jacobi}", "--quiet"]:
        assert opt in out, opt


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as ei:
        main(["run"])
    assert ei.value.code == 2
    with pytest.raises(SystemExit) as ei:
        main(["frobnicate"])
    assert ei.value.code == 2


def test_info_shows_ports_units_parameters(capsys, master_fmus):
    assert main(["info", str(master_fmus["Gain"])]) == 0
    out = capsys.readouterr().out
    assert "model Gain, FMI 2.0" in out
    assert "inputs (6):" in out and "outputs (3):" in out and "parameters (1):" in out
    assert "  u       Real        [m] start=0" in out
    assert "  k  Real        start=1 tunable" in out
    assert "internal" not in out
    assert main(["info", "--all", "--json", str(master_fmus["Gain"])]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [v["name"] for v in doc["outputs"]] == ["y", "ny", "flag"]
    assert doc["outputs"][0]["unit"] == "m"
    assert [v["name"] for v in doc["locals"]] == ["internal"]


def test_info_on_a_bad_file(capsys, tmp_path):
    assert main(["info", str(tmp_path / "x.fmu")]) == 2
    assert "FMU file not found" in capsys.readouterr().err


def test_a_broken_command_module_does_not_break_the_cli(capsys, monkeypatch, master_fmus):
    import cosim.commands as commands

    real = commands.importlib.import_module

    def fake(name, *args):
        if name == "cosim.commands.info":
            raise ImportError("no module named 'somedependency'")
        return real(name, *args)

    monkeypatch.setattr(commands.importlib, "import_module", fake)
    assert main(["info", str(master_fmus["Gain"])]) == 2
    assert ("cosim info: unavailable: cannot import cosim.commands.info: ImportError: no module "
            "named 'somedependency'") in capsys.readouterr().err
    with pytest.raises(SystemExit) as ei:
        main(["check", "--help"])
    assert ei.value.code == 0


def test_fmu_dir_takes_every_fmu_from_one_folder(capsys, master_scenario, master_fmus,
                                                 tmp_path):
    doc = {"format": "1.0",
           "fmus": {"src": {"path": "nowhere/Ramp.fmu"}, "g": {"path": "nowhere/Gain.fmu",
                                                               "parameters": {"v": 0.0,
                                                                              "w": 0.0}}},
           "connections": [{"from": "src.y", "to": "g.u"}, {"from": "src.count", "to": "g.n"},
                           {"from": "src.high", "to": "g.b"}],
           "experiment": {"start": 0.0, "stop": 0.01, "step": 0.001,
                          "unconnected_inputs": "use-start"}}
    sc = master_scenario(doc)
    folder = master_fmus["Gain"].parent
    assert main(["check", str(sc)]) == 2                       # the scenario's own paths
    capsys.readouterr()
    assert main(["check", str(sc), "--fmu-dir", str(folder), "-q"]) == 0
    out = tmp_path / "out"
    assert main(["run", str(sc), "--fmu-dir", str(folder), "--fmu",
                 f"g={master_fmus['Gain']}", "-o", str(out), "-q", "--no-plots"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fmus"]["src"]["path"] == str(folder / "Ramp.fmu")
    assert summary["overrides"]["fmu_dir"] == str(folder)
    capsys.readouterr()
    assert main(["check", str(sc), "--fmu-dir", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert "--fmu-dir" in err and "not a directory" in err
