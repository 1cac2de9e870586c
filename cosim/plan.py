"""The call plan of one macro step, as named data: what the master's loops execute.

Layout (below) builds it once per run over the value stores; the Python loop (source
generated from it: python_loop.py), the C loop (cosim/native/loop.c through native_loop.py)
and benchmarks/native_host.py all execute `Plan.ops()`, so they make the same calls in the
same order.

The stores: per value kind (Real, Integer, Boolean, ...) one ctypes array holds every value
the master reads from the FMUs. Each instance's fmi2Get<Kind> writes one contiguous block of
it; outputs are laid out grouped by consumer, so a consumer's inputs usually are one
contiguous run of the store and its fmi2Set<Kind> reads straight from it (zero copy);
otherwise the runs are memmove'd into a small input buffer at the end of the store first.
Value-reference arrays and buffer pointers are ctypes objects made once.

A step of the plan, per instance in stepping order (Gauss-Seidel) or phase by phase for all
instances (Jacobi): its input Transfers (each after the Moves that gather the values into
one buffer), its DoStep, its output Transfers.

FMI 3 calls are the same ops with fmi3 function names (`Transfer.fmi3`, `DoStep.fmi3`): the
executors pass nValues = n to fmi3Get/Set<Type> (n_vr value references: fewer when an array's
elements are recorded, one reference for all its values, row-major) and the out-flags to
fmi3DoStep. An FMI 3
Boolean transfer goes through a one-byte bool buffer of its own, with a `Convert` between it
and the Boolean store (int, as FMI 2): before the set (store -> bool), after the get
(bool -> store).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

import numpy as np

from .fmi import FMI2_TYPE, FMI3_TYPE, KIND_CTYPE, KINDS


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
    n: int                   # values (nValues of FMI 3)
    ptr: object              # ctypes pointer into the store (or an FMI 3 bool buffer)
    moves: tuple[Move | Convert, ...] = ()     # before the call (sets)
    after: tuple[Convert, ...] = ()            # after the call (gets of FMI 3 Booleans)
    nvr: int | None = None   # value references, when fewer than n (FMI 3 array elements)

    @property
    def n_vr(self) -> int:
        return self.n if self.nvr is None else self.nvr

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


C_TYPE = dict(KIND_CTYPE)
NP_DTYPE = {K: np.dtype(c) for K, c in C_TYPE.items()}


def vr_array(vrs):
    return (ctypes.c_uint * max(len(vrs), 1))(*vrs)


class Layout:
    """The value stores of a run and the plan over them: stores (kind -> ctypes array),
    store_np (numpy views of them), n_get (kind -> values got into its store, the recorded
    region), slot ((instance, variable) -> (kind, index)), plan, and the FMI 3 bool buffers
    the plan refers to by address (_keep)."""

    def __init__(self, checked, instances: dict):
        """Assign store slots, build the get/set transfers of every instance."""
        ck = checked
        self.instances = instances
        order = ck.order
        pos = {n: i for i, n in enumerate(order)}
        conns_by_kind = {K: [c for c in ck.connections if c.src_var.kind == K] for K in KINDS}
        connected_inputs = {(c.dst, c.dst_var.name): c for c in ck.connections}
        self.stores = {}
        self.store_np = {}
        self.n_get = {}
        self.slot: dict[tuple[str, str], tuple[str, int]] = {}  # (inst, var) -> (kind, index)
        plan = Plan(list(order), ck.scenario.algorithm,
                    sets={n: [] for n in order}, gets={n: [] for n in order})
        self._keep = []     # FMI 3 bool buffers (referenced by address from the plan)
        for name in order:
            inst = self.instances[name]
            plan.steps[name] = DoStep(name, inst.raw(inst.fn("DoStep")), inst.component,
                                      inst.fn("DoStep"))
        for K in KINDS:
            conns = conns_by_kind[K]
            # what each instance must get, in store order
            get_lists: dict[str, list] = {n: [] for n in order}
            for f in order:
                seen = set()
                for c in sorted((c for c in conns if c.src == f), key=lambda c: pos[c.dst]):
                    if c.src_var.name not in seen:
                        seen.add(c.src_var.name)
                        get_lists[f].append(c.src_var)
            for inst, v in ck.record:
                if v.kind != K or (inst, v.name) in connected_inputs:
                    continue
                if all(x.name != v.name for x in get_lists[inst]):
                    get_lists[inst].append(v)
            index = {}
            off = 0
            for f in order:
                for v in get_lists[f]:
                    index[(f, v.name)] = off
                    self.slot[(f, v.name)] = (K, off)
                    off += 1
            n_get = off
            # consumers' inputs: ordered by (source position, slot)
            in_plan = {}
            for d in order:
                cs = sorted((c for c in conns if c.dst == d),
                            key=lambda c: index[(c.src, c.src_var.name)])
                if not cs:
                    continue
                src_idx = [index[(c.src, c.src_var.name)] for c in cs]
                runs = []  # (dst_offset_in_block, src_index, length)
                j = 0
                while j < len(src_idx):
                    L = 1
                    while j + L < len(src_idx) and src_idx[j + L] == src_idx[j] + L:
                        L += 1
                    runs.append((j, src_idx[j], L))
                    j += L
                buf_off = None
                if len(runs) > 1:
                    buf_off = off
                    off += len(cs)
                in_plan[d] = (cs, runs, buf_off)
            size = max(off, 1)
            store = (C_TYPE[K] * size)()
            self.stores[K] = store
            self.store_np[K] = np.frombuffer(store, dtype=NP_DTYPE[K])
            self.n_get[K] = n_get
            base = ctypes.addressof(store)
            esz = ctypes.sizeof(C_TYPE[K])
            for f in order:
                gl = get_lists[f]
                if gl:
                    start = index[(f, gl[0].name)]
                    # an array's elements (consecutive, checks.py) share its one reference
                    vrs = [v.vr for v in gl if not v.element or v.element[1] == 0]
                    plan.gets[f].append(self._transfer(
                        self.instances[f], K, False, vrs, base + start * esz, n=len(gl)))
            for d, (cs, runs, buf_off) in in_plan.items():
                vrs = [c.dst_var.vr for c in cs]
                if buf_off is None:
                    moves = ()
                    addr = base + runs[0][1] * esz
                else:
                    moves = tuple(Move(base + (buf_off + j) * esz, base + s * esz, L * esz)
                                  for j, s, L in runs)
                    addr = base + buf_off * esz
                plan.sets[d].append(self._transfer(self.instances[d], K, True, vrs, addr,
                                                   moves))
            for (d, var), c in connected_inputs.items():
                if c.src_var.kind == K:
                    self.slot[(d, var)] = (K, index[(c.src, c.src_var.name)])
        self.plan = plan

    def _transfer(self, inst, K: str, is_set: bool, vrs: list[int], addr: int,
                  moves: tuple = (), n: int | None = None) -> Transfer:
        """The set or get call of n values (default: one per reference) of kind K at store
        address addr: fmi2Set/Get<Kind>, or fmi3Set/Get<Type> (an FMI 3 Boolean through a
        bool buffer and a Convert)."""
        nvr = len(vrs)
        n = nvr if n is None else n
        after: tuple = ()
        if inst.fmi == 3:
            fname = f"fmi3{'Set' if is_set else 'Get'}{FMI3_TYPE[K]}"
        else:
            fname = f"fmi2{'Set' if is_set else 'Get'}{FMI2_TYPE[K]}"
        if inst.fmi == 3 and K == "Boolean":
            buf = (ctypes.c_bool * n)()
            self._keep.append(buf)
            baddr = ctypes.addressof(buf)
            if is_set:
                moves = moves + (Convert(baddr, addr, n, True),)
            else:
                after = (Convert(addr, baddr, n, False),)
            ptr = ctypes.cast(baddr, ctypes.POINTER(ctypes.c_bool))
        else:
            ptr = ctypes.cast(addr, ctypes.POINTER(C_TYPE[K]))
        return Transfer(inst.name, fname, inst.raw(fname), inst.component, vr_array(vrs), n,
                        ptr, moves, after, nvr if nvr != n else None)


__all__ = ["Move", "Convert", "Transfer", "DoStep", "RecordRow", "Plan", "Layout", "C_TYPE",
           "NP_DTYPE", "vr_array"]
