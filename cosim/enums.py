"""FMI Enumerations of any FMU: their items, a value given by item name, names for people.

An Enumeration variable (FMI 2: a ScalarVariable <Enumeration declaredType=...> of a
<SimpleType><Enumeration> in TypeDefinitions, set with fmi2SetInteger; FMI 3: <Enumeration
declaredType=...> of an <EnumerationType>, set with fmi3SetInt64) carries an integer. A
scenario, `--set`, an event or an SSP may give it by item name ("current_loop") or by value
(2); the FMU is set with the value, the CSV records the value, and plots, `cosim info` and the
port tables show the names.

    items_of(fmpy_variable)     ((name, value), ...) from the model description
    resolve(v, value)           (the value to set, None) or (None, why it is refused)
    item_list(v)                'ideal (1), current_loop (2)'
    type_text(v)                'Enumeration Amplifier: ideal (1), current_loop (2)'
    name_of(v, value)           'current_loop', or the value as text when no item has it
    ticks(variables)            value -> name for a plot axis of one enumeration type
"""

from __future__ import annotations

import difflib


def items_of(variable) -> tuple[tuple[str, int], ...]:
    """An FMPy model variable's enumeration items as (name, value), in declaration order;
    () for any other variable (or an Enumeration whose type has no items)."""
    declared = getattr(variable, "declaredType", None)
    if variable.type != "Enumeration" or declared is None:
        return ()
    return tuple((item.name, int(item.value)) for item in declared.items)


def item_list(v) -> str:
    """The items as messages and `cosim info` show them: 'ideal (1), current_loop (2)'."""
    return ", ".join(f"{name} ({value})" for name, value in v.items)


def _type_words(v, fmu: str | None) -> str:
    words = f"enumeration {v.declared_type}" if v.declared_type else "the enumeration"
    return words + (f" of FMU {fmu}" if fmu else "")


def resolve(v, value, fmu: str | None = None):
    """A value for an Enumeration variable `v` (a cosim.fmu.Variable): an item's name gives
    its value, an item's value stays; (value, None), or (None, the reason it is refused)
    naming the allowed items (and `fmu`, the FMU's file name, when given). Other variables
    and other kinds of value pass unchanged (the type check reports those)."""
    if v.type != "Enumeration" or not v.items:
        return value, None
    if isinstance(value, str):
        for name, k in v.items:
            if name == value:
                return k, None
        names = [name for name, _ in v.items]
        near = difflib.get_close_matches(value, names, n=1, cutoff=0.6)
        hint = f" (did you mean {near[0]}?)" if near else ""
        return None, (f"{value!r} is not an item of {_type_words(v, fmu)}{hint}; items: "
                      f"{item_list(v)}")
    if isinstance(value, int) and not isinstance(value, bool):
        if any(k == value for _, k in v.items):
            return value, None
        return None, (f"{value} is not the value of an item of {_type_words(v, fmu)}; items: "
                      f"{item_list(v)}")
    return value, None


def type_text(v) -> str:
    """A variable's type as `cosim info` and the port tables show it; an Enumeration with its
    type and items: 'Enumeration Amplifier: ideal (1), current_loop (2)'."""
    if v.type != "Enumeration" or not v.items:
        return v.type
    return f"Enumeration {v.declared_type}: {item_list(v)}" if v.declared_type else \
        f"Enumeration: {item_list(v)}"


def name_of(v, value) -> str:
    """The item name of an Enumeration's value (its number as text when no item has it)."""
    for name, k in v.items:
        if k == value:
            return name
    return str(value)


def ticks(variables) -> dict[int, str]:
    """Named values for a plot's y axis: value -> item name when every variable is an
    Enumeration of one and the same type, else {}."""
    variables = list(variables)
    if not variables or any(v.type != "Enumeration" or not v.items for v in variables):
        return {}
    first = variables[0]
    if any((v.fmi, v.declared_type, v.items) != (first.fmi, first.declared_type, first.items)
           for v in variables):
        return {}
    return {k: name for name, k in first.items}
