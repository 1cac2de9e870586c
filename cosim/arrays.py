"""FMI 3 array variables recorded element-wise: an array output becomes one column per
element, named as FMPy's results and the FMI 3 structured naming convention name them with
1-based indices (`y[1]`, `y[2]`, ...; `A[1,1]`, `A[1,2]`, ... row-major, the order FMI 3
serialises an array's values in). An element is a scalar Variable carrying its array's value
reference and its place (Variable.element): the plan gets all elements of an array with one
reference (cosim/plan.py). The sizes are the dimensions' `start` or the start value of the
structural parameter a dimension names (cosim never changes a structural parameter)."""

from __future__ import annotations

import dataclasses
import itertools

from .fmi import KIND_OF_TYPE3


def array_size(info, v) -> tuple[int, ...] | str:
    """The array's dimensions as integers, or why they are not known."""
    dims = []
    for d in v.shape:
        if isinstance(d, str):
            p = info.variables.get(d)
            text = p.start if p is not None else None
            try:
                d = int(str(text))
            except (TypeError, ValueError):
                return (f"its dimension {d!r} has no integer start value"
                        if p is not None else f"its dimension {d!r} is not a variable")
        if int(d) < 0:
            return f"dimension {d} < 0"
        dims.append(int(d))
    return tuple(dims)


def recordable_array(v) -> bool:
    """An FMI 3 array of a type the loop moves (its elements can be recorded)."""
    return bool(v.shape) and v.fmi == 3 and KIND_OF_TYPE3.get(v.type) is not None


def elements(v, dims: tuple[int, ...]) -> list:
    """The element Variables of array v of these dimensions, row-major."""
    n = 1
    for d in dims:
        n *= d
    out = []
    for k, index in enumerate(itertools.product(*(range(1, d + 1) for d in dims))):
        out.append(dataclasses.replace(
            v, name=f"{v.name}[{','.join(map(str, index))}]", shape=(), start=None,
            element=(v.name, k, n)))
    return out


__all__ = ["array_size", "recordable_array", "elements"]
