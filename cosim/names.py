"""Names in a scenario: 'instance.variable', the closest names to a misspelt one, and the
variable patterns ('*' any run of characters, '?' one) that connections and recordings use."""

from __future__ import annotations

import difflib
import re


def split_name(qname: str) -> tuple[str, str]:
    inst, _, var = qname.partition(".")
    return inst, var


def closest(name: str, candidates, n: int = 5) -> list[str]:
    cands = list(candidates)
    low = {c.lower(): c for c in cands}
    hits = []
    if name.lower() in low and low[name.lower()] != name:
        hits.append(low[name.lower()])
    for c in difflib.get_close_matches(name, cands, n=n, cutoff=0.5):
        if c not in hits:
            hits.append(c)
    # names that contain the wanted one (u -> u_in) or are contained in it (y_out -> y)
    nl = name.lower()
    subs = sorted((c for c in cands if c not in hits and
                   (nl in c.lower() or (len(c) >= max(2, len(name) // 2) and c.lower() in nl))),
                  key=lambda c: (abs(len(c) - len(name)), c))
    hits += subs
    return hits[:n]


def closest_hint(name: str, candidates) -> str:
    hits = closest(name, candidates)
    return f" (closest: {', '.join(hits)})" if hits else ""


def is_pattern(var: str) -> bool:
    return "*" in var or "?" in var


def pattern_regex(var_pattern: str) -> re.Pattern:
    """'*' matches any run of characters (captured), '?' exactly one (captured)."""
    out = ""
    for ch in var_pattern:
        if ch == "*":
            out += "(.*?)"
        elif ch == "?":
            out += "(.)"
        else:
            out += re.escape(ch)
    return re.compile(f"^{out}$")


def substitute(var_pattern: str, captures: tuple[str, ...]) -> str:
    it = iter(captures)
    return "".join(next(it) if ch in "*?" else ch for ch in var_pattern)


def wildcard_count(var_pattern: str) -> int:
    return sum(ch in "*?" for ch in var_pattern)


def expand_pattern(var_pattern: str, names) -> dict[tuple[str, ...], str]:
    """Match a variable pattern against names; captures -> name, in the names' order."""
    rx = pattern_regex(var_pattern)
    out = {}
    for n in names:
        m = rx.match(n)
        if m:
            out[m.groups()] = n
    return out


__all__ = ["split_name", "closest", "closest_hint", "is_pattern", "pattern_regex", "substitute",
           "wildcard_count", "expand_pattern"]
