"""The Python executor of a plan: source generated for it (compile_loop), calls unrolled,
every object a local, one status test per call; and the plan's ops made one by one from
Python (the start-up's propagation, the end of a terminating step). Used where the C loop
(native_loop.py) cannot be had: both make the same calls in the same order, the same bits."""

from __future__ import annotations

import ctypes

import numpy as np

from .plan import Convert, DoStep, Move, Transfer


def converter(cache: dict, op: Convert):
    """A no-argument function doing `op` (numpy over the two buffers), cached per op."""
    fn = cache.get(op)
    if fn is None:
        ints = np.frombuffer((ctypes.c_int * op.n).from_address(
            op.src if op.to_bool else op.dst), dtype=np.intc)
        bools = np.frombuffer((ctypes.c_uint8 * op.n).from_address(
            op.dst if op.to_bool else op.src), dtype=np.uint8)
        src, dst = (ints, bools) if op.to_bool else (bools, ints)
        fn = cache[op] = lambda: np.not_equal(src, 0, out=dst)
    return fn


def pre(cache: dict, op) -> None:
    """Do a Move or a Convert of the plan."""
    if isinstance(op, Move):
        ctypes.memmove(op.dst, op.src, op.nbytes)
    else:
        converter(cache, op)()


def call(tr: Transfer) -> int:
    """Make a Transfer's set or get call; its status."""
    if tr.fmi3:
        return tr.fn(tr.component, tr.vrs, tr.n_vr, tr.ptr, tr.n)
    return tr.fn(tr.component, tr.vrs, tr.n, tr.ptr)


def compile_loop(m):
    """Generate the hot loop as Python source, unrolled over the plan's calls, with every
    function pointer, component, value-reference array and buffer bound as a local."""
    env: dict = {"memmove": ctypes.memmove, "status": m._status,
                 "step3": m._step3_status}
    lines: list[str] = []
    n = 0

    def bind(obj) -> str:
        nonlocal n
        n += 1
        env[f"o{n}"] = obj
        return f"o{n}"

    comps = {name: bind(ctypes.c_void_p(m.instances[name].component))
             for name in m.ck.order}
    ind = " " * 12
    for op in m.plan.ops():
        if isinstance(op, Move):
            lines.append(f"{ind}memmove({op.dst}, {op.src}, {op.nbytes})")
            continue
        if isinstance(op, Convert):
            lines.append(f"{ind}{bind(converter(m._converters, op))}()")
            continue
        if isinstance(op, DoStep) and op.fmi3:
            # out-flags reset before each call (as the C loop's locals), checked after
            ev, te, er, last = (bind(x) for x in (ctypes.c_bool(), ctypes.c_bool(),
                                                  ctypes.c_bool(), ctypes.c_double()))
            ptrs = ", ".join(bind(ctypes.pointer(env[x])) for x in (ev, te, er, last))
            lines.append(f"{ind}{ev}.value = {te}.value = {er}.value = False")
            lines.append(f"{ind}{last}.value = t")
            lines.append(f"{ind}st = {bind(op.fn)}({comps[op.instance]}, t, h, True, "
                         f"{ptrs})")
            lines.append(f"{ind}if st or {te}.value or {er}.value or {ev}.value:")
            lines.append(f"{ind}    step3(st, {op.instance!r}, k, {ev}.value, {te}.value, "
                         f"{er}.value, {last}.value)")
            continue
        if isinstance(op, DoStep):
            args = [comps[op.instance], "t", "h", "1"]
        else:
            args = [comps[op.instance], bind(op.vrs), str(op.n_vr), bind(op.ptr)]
            if op.fmi3:
                args.append(str(op.n))
        lines.append(f"{ind}st = {bind(op.fn)}({', '.join(args)})")
        lines.append(f"{ind}if st:")
        lines.append(f"{ind}    status(st, {op.instance!r}, {op.function!r}, k)")
    body = lines
    lines = []
    rec = [f"                memmove({r.base} + (row % {m.ring}) * {r.row_bytes}, "
           f"{r.src}, {r.row_bytes})" for r in m.plan.records]
    bound = ", ".join(f"{k}={k}" for k in env)  # defaults: locals, not globals
    head = [
        f"def loop(k0, k1, start, h, dec, row, next_rec, nxt, special, finish, {bound}):",
        "    k = k0",
        "    try:",
        "        for k in range(k0, k1):",
        "            if k == nxt:",
        "                nxt = special(k, row)",
        "            if k == next_rec:",
        *(rec or ["                pass"]),
        "                row += 1",
        "                next_rec += dec",
        "            t = start + k * h",
    ]
    tail = [
        "        k = k1",
        "    finally:",
        "        finish(k, row, next_rec)",
    ]
    src = "\n".join(head + body + tail) + "\n"
    code = compile(src, f"<cosim loop {m.sc.file}>", "exec")
    exec(code, env)
    m.loop_source = src
    return env["loop"]


__all__ = ["compile_loop", "converter", "pre", "call"]
