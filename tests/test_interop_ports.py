"""docs/ports.md holds the port tables of the built FMUs, generated from their model
descriptions (cosim/porttable.py); this fails when it differs from what the FMUs give."""

import subprocess
import sys
from pathlib import Path

import pytest

from cosim.errors import BadInput
from cosim.fmu import read_model_info
from cosim.porttable import BEGIN, END, render_section, render_table, splice

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))


DOC = ROOT / "docs" / "ports.md"
ORDER = ("MaglevPlanarMotor", "PowerEstimator", "FalseGapController", "DesiredGapController",
         "ObserverController")


@pytest.fixture(scope="module")
def fmus(python_fmus):
    dest = next(iter(python_fmus.values())).parent      # built once per session (conftest)
    return [dest / f"{n}.fmu" for n in ORDER]


def test_docs_ports_md_equals_the_built_fmus(fmus):
    doc = DOC.read_text(encoding="utf-8")
    assert splice(doc, render_section(fmus)) == doc, (
        "docs/ports.md is out of date: cosim build, then cosim ports "
        + " ".join(f"fmus/{n}.fmu" for n in ORDER) + " --update docs/ports.md")


def test_port_table_rows(fmus):
    info = read_model_info(fmus[0])
    table = render_table(fmus[0]).splitlines()
    assert table[0] == "| variable | causality | type | unit | description |"
    for name, rest in (("i_A1", "input | Real | A"), ("z", "output | Real | m"),
                       ("contact", "output | Boolean | "), ("seed", "parameter | Integer | ")):
        desc = info.variables[name].description
        assert desc
        assert f"| `{name}` | {rest} | {desc} |".replace("|  |", "| |").replace("  ", " ") in [
            row.replace("|  |", "| |").replace("  ", " ") for row in table]
    kinds = [row.split("|")[2].strip() for row in table[2:]]
    assert kinds == sorted(kinds, key=["input", "output", "parameter"].index)


def test_cli_check_and_update(fmus, tmp_path):
    doc = tmp_path / "ports.md"
    doc.write_text(f"# x\n\n{BEGIN}\nstale\n{END}\ntail\n")
    base = [sys.executable, "-m", "cosim.cli", "ports", *map(str, fmus)]
    r = subprocess.run([*base, "--check", str(doc)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 1 and "differs from the FMUs' model descriptions" in r.stderr
    r = subprocess.run([*base, "--update", str(doc)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0
    text = doc.read_text()
    assert text.startswith(f"# x\n\n{BEGIN}\n## MaglevPlanarMotor") and text.endswith(
        f"{END}\ntail\n")
    r = subprocess.run([*base, "--check", str(doc)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0


def test_missing_markers_is_bad_input():
    with pytest.raises(BadInput, match="markers"):
        splice("no markers here", "x", "doc.md")


# --- the README's port-contract table ---------------------------------------------------

README = ROOT / "README.md"
CONTRACT_ROWS = {"plant": "MaglevPlanarMotor", "power estimator": "PowerEstimator",
                 "takeoff/landing controller": "FalseGapController"}


def _contract_ports(cell: str):
    """`name` [unit] groups of a README cell -> [(name, unit)], ranges `i_A1`..`i_D3`
    expanded over the coils, names separated by spaces in one backtick group."""
    import re

    coils = [f"{u}{j}" for u in "ABCD" for j in (1, 2, 3)]
    out = []
    for group, unit in re.findall(r"((?:`[^`]+`(?:\.\.`[^`]+`)?(?:, )?)+)\s*\[([^\]]+)\]",
                                  cell):
        for a, b in re.findall(r"`([^`]+)`(?:\.\.`([^`]+)`)?", group):
            if b:
                prefix, lo, hi = a[:-2], a[-2:], b[-2:]
                names = [prefix + c for c in coils[coils.index(lo):coils.index(hi) + 1]]
            else:
                names = a.split()
            out += [(n, unit) for n in names]
    return out


def test_readme_contract_table_matches_the_built_fmus(fmus):
    from fmpy import read_model_description

    by_name = {f.stem: read_model_description(str(f)) for f in fmus}
    lines = README.read_text(encoding="utf-8").splitlines()
    start = lines.index("## Port contract (what a swapped-in FMU must offer)")
    rows = [ln for ln in lines[start:] if ln.startswith("| ") and "---" not in ln][1:4]
    assert len(rows) == 3
    checked = 0
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        md = by_name[CONTRACT_ROWS[cells[0]]]
        variables = {v.name: v for v in md.modelVariables}
        for col, causality in ((1, "input"), (2, "output")):
            for name, unit in _contract_ports(cells[col]):
                v = variables.get(name)
                assert v is not None, f"README names {name} for {cells[0]}: not in the FMU"
                assert v.causality == causality, name
                want = None if unit.split(":")[0] in ("Boolean", "Integer") else unit
                assert (v.unit or (v.declaredType.unit if v.declaredType else None)) == want, \
                    name
                checked += 1
    assert checked > 80
