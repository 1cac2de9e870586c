"""The call plan of one macro step, as named data: what the master's loops execute.

Master._layout (stepping.py) builds it once per run over the value stores; the Python loop
(source generated from it), the C loop (cosim/native/loop.c) and benchmarks/native_host.py
all execute `Plan.ops()`, so they make the same calls in the same order.

A step of the plan, per instance in stepping order (Gauss-Seidel) or phase by phase for all
instances (Jacobi): its input Transfers (each after the Moves that gather the values into
one buffer), its DoStep, its output Transfers.

FMI 3 calls are the same ops with fmi3 function names (`Transfer.fmi3`, `DoStep.fmi3`): the
executors pass nValues = n to fmi3Get/Set<Type> and the out-flags to fmi3DoStep. An FMI 3
Boolean transfer goes through a one-byte bool buffer of its own, with a `Convert` between it
and the Boolean store (int, as FMI 2): before the set (store -> bool), after the get
(bool -> store).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Move:
    """memmove(dst, src, nbytes): gather a run of the store into an input buffer."""

    dst: int
    src: int
    nbytes: int


@dataclass(frozen=True)
class Convert:
    """n Booleans between the store (int) and an FMI 3 bool buffer (one byte each):
    to_bool: dst[j] = (src[j] != 0) from int to bool; else from bool (any non-zero byte is
    true) to int 0/1."""

    dst: int
    src: int
    n: int
    to_bool: bool


@dataclass(frozen=True)
class Transfer:
    """fmi2Set<Kind> / fmi3Set<Type> (inputs from the store) or fmi2Get<Kind> /
    fmi3Get<Type> (outputs into the store)."""

    instance: str
    function: str            # e.g. "fmi2SetReal", "fmi3GetFloat64"; the label of a failure
    fn: object               # the ctypes function
    component: int           # fmi2Component / fmi3Instance
    vrs: object              # ctypes array of value references
    n: int
    ptr: object              # ctypes pointer into the store (or an FMI 3 bool buffer)
    moves: tuple[Move | Convert, ...] = ()     # before the call (sets)
    after: tuple[Convert, ...] = ()            # after the call (gets of FMI 3 Booleans)

    @property
    def is_set(self) -> bool:
        return self.function[4:7] == "Set"

    @property
    def fmi3(self) -> bool:
        return self.function.startswith("fmi3")


@dataclass(frozen=True)
class DoStep:
    instance: str
    fn: object
    component: int
    function: str = "fmi2DoStep"

    @property
    def fmi3(self) -> bool:
        return self.function == "fmi3DoStep"


@dataclass(frozen=True)
class RecordRow:
    """Per value kind: copy the store's get-region (src, row_bytes) to row r of the
    recording at base + r * row_bytes."""

    base: int
    row_bytes: int
    src: int


@dataclass
class Plan:
    order: list[str]
    algorithm: str                                   # gauss-seidel | jacobi
    sets: dict[str, list[Transfer]] = field(default_factory=dict)
    gets: dict[str, list[Transfer]] = field(default_factory=dict)
    steps: dict[str, DoStep] = field(default_factory=dict)
    records: list[RecordRow] = field(default_factory=list)

    @property
    def fmi3(self) -> bool:
        """True when any call is an FMI 3 call."""
        return any(s.fmi3 for s in self.steps.values())

    def ops(self) -> list[Move | Convert | Transfer | DoStep]:
        """One macro step, flattened in execution order (Moves and Converts before their
        set Transfer, Converts after their get Transfer)."""
        def sets(name):
            out = []
            for tr in self.sets.get(name, ()):
                out += [*tr.moves, tr]
            return out

        def gets(name):
            out = []
            for tr in self.gets.get(name, ()):
                out += [tr, *tr.after]
            return out

        if self.algorithm == "jacobi":
            return ([op for n in self.order for op in sets(n)]
                    + [self.steps[n] for n in self.order]
                    + [g for n in self.order for g in gets(n)])
        return [op for n in self.order
                for op in [*sets(n), self.steps[n], *gets(n)]]


__all__ = ["Move", "Convert", "Transfer", "DoStep", "RecordRow", "Plan"]
