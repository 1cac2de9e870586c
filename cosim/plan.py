"""The call plan of one macro step, as named data: what the master's loops execute.

Master._layout (stepping.py) builds it once per run over the value stores; the Python loop
(source generated from it), the C loop (cosim/native/loop.c) and benchmarks/native_host.py
all execute `Plan.ops()`, so they make the same calls in the same order.

A step of the plan, per instance in stepping order (Gauss-Seidel) or phase by phase for all
instances (Jacobi): its input Transfers (each after the Moves that gather the values into
one buffer), its DoStep, its output Transfers.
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
class Transfer:
    """fmi2Set<Kind> (inputs from the store) or fmi2Get<Kind> (outputs into the store)."""

    instance: str
    function: str            # e.g. "fmi2SetReal"; also the label of a failure
    fn: object               # the ctypes function
    component: int           # fmi2Component
    vrs: object              # ctypes array of value references
    n: int
    ptr: object              # ctypes pointer into the store
    moves: tuple[Move, ...] = ()

    @property
    def is_set(self) -> bool:
        return self.function.startswith("fmi2Set")


@dataclass(frozen=True)
class DoStep:
    instance: str
    fn: object
    component: int
    function: str = "fmi2DoStep"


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

    def ops(self) -> list[Move | Transfer | DoStep]:
        """One macro step, flattened in execution order (Moves before their Transfer)."""
        def sets(name):
            out = []
            for tr in self.sets.get(name, ()):
                out += [*tr.moves, tr]
            return out

        if self.algorithm == "jacobi":
            return ([op for n in self.order for op in sets(n)]
                    + [self.steps[n] for n in self.order]
                    + [g for n in self.order for g in self.gets.get(n, ())])
        return [op for n in self.order
                for op in [*sets(n), self.steps[n], *self.gets.get(n, ())]]


__all__ = ["Move", "Transfer", "DoStep", "RecordRow", "Plan"]
