"""The validation rows as tables (text for the terminal, Markdown for docs and the README):
one home that the paper's report and the observer's cases both use."""

from __future__ import annotations

from .cases import Row

HEAD = ("case", "quantity", "paper", "equations", "simulated", "tolerance", "pass")


def _cells(r: Row):
    return (r.case, r.quantity, r.paper, r.equations, r.simulated, r.tolerance,
            "PASS" if r.passed else "FAIL")


def text_table(rows: list[Row], head=HEAD) -> str:
    cells = [head] + [_cells(r) for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(head))]
    lines = ["  ".join(c[i].ljust(widths[i]) for i in range(len(head))) for c in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def markdown_table(rows: list[Row], head=HEAD) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(_cells(r)) + " |" for r in rows]
    return "\n".join(out)
