"""What the FMI standards fix and the master relies on: the status codes and one table of the
variable types (FMI 2.0 and 3.0), from which every per-type lookup of cosim is derived."""

from __future__ import annotations

import ctypes

# fmi2Status / fmi3Status: the same numbers in both standards
OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS_NAMES = {OK: "OK", WARNING: "Warning", DISCARD: "Discard", ERROR: "Error",
                FATAL: "Fatal", PENDING: "Pending"}

_INTS3 = ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
# One row per type: FMI version, type name, ctypes element type of its Set/Get buffers, the
# <Type> of fmi<v>Set<Type>/fmi<v>Get<Type>, the value kind (store) the loop moves it in (None:
# not moved) and the SSP 1.0 connector type. FMI 2 Real and FMI 3 Float64 are one kind
# (double), FMI 2 Integer and FMI 3 Int32 one (int32), Boolean one (stored as FMI 2's int; FMI
# 3's one-byte bool is converted on the way in and out); FMI 3 enumerations travel as Int64.
TYPES = (
    (2, "Real", ctypes.c_double, "Real", "Real", "Real"),
    (2, "Integer", ctypes.c_int, "Integer", "Integer", "Integer"),
    (2, "Enumeration", ctypes.c_int, "Integer", "Integer", "Integer"),
    (2, "Boolean", ctypes.c_int, "Boolean", "Boolean", "Boolean"),
    (2, "String", ctypes.c_char_p, "String", None, "String"),
    (3, "Float64", ctypes.c_double, "Float64", "Real", "Real"),
    (3, "Float32", ctypes.c_float, "Float32", "Float32", "Real"),
    *((3, t, getattr(ctypes, f"c_{t.lower()}"), t, "Integer" if t == "Int32" else t, "Integer")
      for t in _INTS3),
    (3, "Enumeration", ctypes.c_int64, "Int64", "Int64", "Integer"),
    (3, "Boolean", ctypes.c_bool, "Boolean", "Boolean", "Boolean"),    # C bool: one byte
    (3, "String", ctypes.c_char_p, "String", None, "String"),
)

# FMI 2.0 type name -> (ctypes element type, set function, get function)
CTYPES = {t: (c, f"fmi2Set{f}", f"fmi2Get{f}") for v, t, c, f, _, _ in TYPES if v == 2}
# FMI 3.0 type name -> (ctypes element type, the <Type> of fmi3Set<Type>/fmi3Get<Type>)
CTYPES3 = {t: (c, f) for v, t, c, f, _, _ in TYPES if v == 3}
KIND_OF_TYPE = {t: k for v, t, _, _, k, _ in TYPES if v == 2 and k}
KIND_OF_TYPE3 = {t: k for v, t, _, _, k, _ in TYPES if v == 3 and k}
SSC_TYPE = {t: s for v, t, _, _, _, s in TYPES if v == 2}
SSC_TYPE3 = {t: s for v, t, _, _, _, s in TYPES if v == 3}
# kind -> ctypes element type of its store, every kind in a fixed order (the FMI 2 kinds first)
KIND_CTYPE = {
    "Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int,
    "Float32": ctypes.c_float, "Int8": ctypes.c_int8, "UInt8": ctypes.c_uint8,
    "Int16": ctypes.c_int16, "UInt16": ctypes.c_uint16, "UInt32": ctypes.c_uint32,
    "Int64": ctypes.c_int64, "UInt64": ctypes.c_uint64,
}
KINDS = tuple(KIND_CTYPE)
# kind -> the <Type> of the FMI 2 / FMI 3 Set and Get functions that move it
FMI2_TYPE = {k: f for v, t, _, f, k, _ in TYPES if v == 2 and k and t != "Enumeration"}
FMI3_TYPE = {k: f for v, t, _, f, k, _ in TYPES if v == 3 and k}
FLOAT_KINDS = ("Real", "Float32")
FLOAT_TYPES = tuple(t for _, t, _, _, k, _ in TYPES if k in FLOAT_KINDS)   # repr in the CSV
INT_TYPES = tuple(dict.fromkeys(t for _, t, _, _, k, _ in TYPES
                                if k and k not in FLOAT_KINDS and t != "Boolean"))


def type_label(v) -> str:
    """'FMI 3 Float64', 'FMI 2 Real': a variable's type as its FMU declares it."""
    return f"FMI {v.fmi} {v.type}" + ("[]" if v.shape else "")


def io_functions(v) -> tuple[object, str, str]:
    """(ctypes element type, set function, get function) of a variable, by FMI version."""
    if v.fmi == 3:
        ctype, t = CTYPES3[v.type]
        return ctype, f"fmi3Set{t}", f"fmi3Get{t}"
    return CTYPES[v.type]


__all__ = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING", "STATUS_NAMES", "TYPES",
           "CTYPES", "CTYPES3", "KIND_OF_TYPE", "KIND_OF_TYPE3", "SSC_TYPE", "SSC_TYPE3",
           "KIND_CTYPE", "KINDS", "FMI2_TYPE", "FMI3_TYPE", "FLOAT_KINDS", "FLOAT_TYPES",
           "INT_TYPES", "type_label", "io_functions"]
