"""Markdown port tables from FMUs' model descriptions, and their upkeep in a document.

    render_table(fmu)                   one table: variable, causality, type, unit, description
    render_section(fmus)                a heading and a table per FMU
    update_document(path, fmus)         replace what lies between the markers
    python -m cosim.porttable DOC FMU... [--check]

The generated text goes between `<!-- ports:begin -->` and `<!-- ports:end -->`; the rest
of the document is left alone. Generic: only the model descriptions are read.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .enums import type_text
from .errors import BadInput, Issue
from .modeldesc import FmuReadError, read_model_info

BEGIN = "<!-- ports:begin -->"
END = "<!-- ports:end -->"
CAUSALITY_ORDER = {"input": 0, "output": 1, "parameter": 2, "calculatedParameter": 3,
                   "independent": 4, "local": 5}


def _cell(text) -> str:
    return str(text or "").replace("|", "\\|").replace("\n", " ").strip()


def render_table(fmu, causalities=("input", "output", "parameter")) -> str:
    """The Markdown table of an FMU's variables of the given causalities (inputs, outputs,
    parameters, in that order; each in model-description order)."""
    try:
        info = read_model_info(fmu)
    except FmuReadError as e:
        raise BadInput(Issue(str(e), file=str(fmu))) from None
    rows = [v for v in info.variables.values() if v.causality in causalities]
    rows.sort(key=lambda v: CAUSALITY_ORDER.get(v.causality, 9))  # stable
    out = ["| variable | causality | type | unit | description |",
           "| --- | --- | --- | --- | --- |"]
    for v in rows:
        out.append(f"| `{_cell(v.name)}` | {v.causality} | {_cell(type_text(v))} | "
                   f"{_cell(v.unit)} | "
                   f"{_cell(v.description)} |")
    return "\n".join(out)


def render_section(fmus, heading_level: int = 2) -> str:
    """A heading (model name, file name, description) and a table per FMU."""
    parts = []
    for f in fmus:
        try:
            info = read_model_info(f)
        except FmuReadError as e:
            raise BadInput(Issue(str(e), file=str(f))) from None
        import zipfile
        from xml.etree import ElementTree as ET

        with zipfile.ZipFile(f) as z:
            desc = ET.fromstring(z.read("modelDescription.xml")).get("description") or ""
        parts.append(f"{'#' * heading_level} {info.model_name} (`{Path(f).name}`)\n\n"
                     + (f"{desc.strip()}\n\n" if desc.strip() else "") + render_table(f))
    return "\n\n".join(parts)


def splice(document: str, generated: str, label: str = "document") -> str:
    """The document with the text between the markers replaced by `generated`."""
    b, e = document.find(BEGIN), document.find(END)
    if b < 0 or e < 0 or e < b:
        raise BadInput(Issue(f"markers {BEGIN} ... {END} not found (in this order)", file=label))
    return document[: b + len(BEGIN)] + "\n" + generated.rstrip() + "\n" + document[e:]


def update_document(path, fmus, check: bool = False) -> bool:
    """Regenerate the tables in `path`; True when it changed (with check=True: would
    change; the file is then not written)."""
    path = Path(path)
    try:
        old = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BadInput(Issue("file not found", file=str(path))) from None
    new = splice(old, render_section(fmus), str(path))
    if new != old and not check:
        path.write_text(new, encoding="utf-8")
    return new != old


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cosim.porttable",
                                 description="Regenerate the port tables of a Markdown "
                                             f"document between {BEGIN} and {END}.")
    ap.add_argument("document")
    ap.add_argument("fmus", nargs="+", metavar="FMU")
    ap.add_argument("--check", action="store_true",
                    help="do not write; exit 1 when the document is out of date")
    a = ap.parse_args(argv)
    try:
        changed = update_document(a.document, a.fmus, check=a.check)
    except BadInput as e:
        print(e.report(), file=sys.stderr)
        return 2
    if a.check:
        if changed:
            print(f"{a.document} is out of date; regenerate it with: python -m cosim.porttable "
                  f"{a.document} {' '.join(a.fmus)}", file=sys.stderr)
        return 1 if changed else 0
    print(f"{a.document}: {'updated' if changed else 'up to date'}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
