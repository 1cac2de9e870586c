"""The project's own commands (build, validate): plugged into the generic cosim CLI through
the entry-point group `cosim.commands`, and cosim itself importing nothing of the project."""

from __future__ import annotations

import ast
import importlib.metadata
import sys
import types
from pathlib import Path

from cosim.cli import main

ROOT = Path(__file__).resolve().parent.parent


def test_project_commands_come_from_entry_points():
    eps = {ep.name: ep.value for ep in importlib.metadata.entry_points(group="cosim.commands")}
    assert eps == {"build": "models.cli", "validate": "validation.cli"}
    assert not (ROOT / "cosim" / "commands" / "build.py").exists()
    assert not (ROOT / "cosim" / "commands" / "validate.py").exists()


def imported_modules(path: Path) -> set[str]:
    """Every module a file imports, at any depth (lazy imports inside functions included)."""
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "import_module" \
                and node.args and isinstance(node.args[0], ast.Constant):
            out.add(node.args[0].value)
    return out


def test_cosim_imports_nothing_of_the_project():
    """The master is generic: no import of models, validation or maglev anywhere in cosim/,
    and no project name in its sources."""
    for f in sorted((ROOT / "cosim").rglob("*.py")):
        bad = {m for m in imported_modules(f) if m.split(".")[0] in
               ("models", "validation", "maglev")}
        assert not bad, f"{f.relative_to(ROOT)} imports {sorted(bad)}"
        text = f.read_text()
        for word in ("MAGLEV", "maglev", "MaglevPlanarMotor"):
            assert word not in text, f"{f.relative_to(ROOT)} names {word}"


def test_build_without_models_build(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "models.build", None)
    assert main(["build"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("cosim build: models.build is not available (yet)")
    assert "build_all(dest, force=False)" in err


def test_build_calls_build_all_with_dest_and_force(capsys, monkeypatch, tmp_path):
    calls = []
    fake = types.ModuleType("models.build")
    fake.build_all = lambda dest, force=False: calls.append((dest, force)) or ["a.fmu"]
    monkeypatch.setitem(sys.modules, "models.build", fake)
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "scenarios").mkdir()
    monkeypatch.chdir(tmp_path / "scenarios")
    assert main(["build"]) == 0
    assert main(["build", "--force", "--dest", "elsewhere"]) == 0
    assert main(["build", "--scenario", str(tmp_path / "scenarios" / "s.json")]) == 0
    assert calls == [(tmp_path / "fmus", False), (Path("elsewhere"), True),
                     (tmp_path / "fmus", False)]
    assert capsys.readouterr().out == ""      # build_all reports each FMU itself


def test_build_native_dispatches_to_models_build_native(monkeypatch, tmp_path):
    calls = []
    fake = types.ModuleType("models.build_native")
    fake.build_all = lambda dest, force=False, me_dest=None: calls.append((dest, force,
                                                                           me_dest))
    monkeypatch.setitem(sys.modules, "models.build_native", fake)
    (tmp_path / "pyproject.toml").write_text("")
    monkeypatch.chdir(tmp_path)
    assert main(["build", "--native"]) == 0       # the ME plant into a folder of its own
    assert calls == [(tmp_path / "fmus" / "native", False, tmp_path / "fmus" / "native_me")]




def test_build_fmi3_needs_native_and_dispatches_with_the_version(capsys, monkeypatch, tmp_path):
    calls = []
    fake = types.ModuleType("models.build_native")
    fake.build_all = lambda dest, force=False, fmi_version=2, me_dest=None: calls.append(
        (dest, fmi_version, me_dest))
    monkeypatch.setitem(sys.modules, "models.build_native", fake)
    (tmp_path / "pyproject.toml").write_text("")
    monkeypatch.chdir(tmp_path)
    assert main(["build", "--fmi3"]) == 2
    assert "--native" in capsys.readouterr().err and calls == []
    assert main(["build", "--native", "--fmi3"]) == 0
    assert calls == [(tmp_path / "fmus" / "native3", 3, tmp_path / "fmus" / "native3_me")]
