"""What a value of an FMI variable may be, in the words the checks' messages use: whether the
loop moves it (connectable), the range of its integer type, whether a JSON value fits it,
how a type and a value are named."""

from __future__ import annotations

from .fmi import FLOAT_TYPES, INT_TYPES, KIND_CTYPE, type_label
from .modeldesc import Variable


def connectable(v: Variable) -> bool:
    """Whether the loop can move (connect, record, plot) the variable's values."""
    return v.kind is not None


def int_range(v: Variable) -> tuple[int, int]:
    import ctypes

    c = KIND_CTYPE[v.kind]
    bits = 8 * ctypes.sizeof(c)
    signed = c(-1).value == -1
    return (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)



def value_fits(var: Variable, value) -> bool:
    if var.type in FLOAT_TYPES:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if var.type in INT_TYPES:
        if not isinstance(value, int) or isinstance(value, bool):
            return False
        if var.kind is None:
            return True
        lo, hi = int_range(var)
        return lo <= value <= hi
    if var.type == "Boolean":
        return isinstance(value, bool)
    if var.type == "String":
        return isinstance(value, str)
    return False


def type_words(v: Variable) -> str:
    return type_label(v) if v.fmi == 3 else v.type


def range_note(v: Variable, value) -> str:
    if v.type in INT_TYPES and v.kind is not None and isinstance(value, int) \
            and not isinstance(value, bool):
        lo, hi = int_range(v)
        return f" (out of its range {lo} .. {hi})"
    return ""


SAME_KIND = ("FMI 2 Real = FMI 3 Float64, FMI 2 Integer = FMI 3 Int32 and Boolean = Boolean "
             "connect across versions; other types only to the same type")


def same_kind_note(s: Variable, d: Variable) -> str:
    if "Enumeration" in (s.type, d.type):
        if s.type == d.type:     # across versions: int (FMI 2) and Int64 (FMI 3)
            return ("an FMI 2 Enumeration (int) and an FMI 3 Enumeration (Int64) are "
                    "different sizes; " + SAME_KIND)
        return "an Enumeration connects only to the same enumeration; " + SAME_KIND
    return SAME_KIND


def json_kind(value) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "number"
    return "string"


def a_or_an(word: str) -> str:
    return ("an " if word[0] in "aeiou" else "a ") + word


def as_json(value) -> str:
    import json

    return json.dumps(value)


__all__ = ["connectable", "int_range", "value_fits", "type_words", "range_note", "SAME_KIND",
           "same_kind_note", "json_kind", "a_or_an", "as_json"]
