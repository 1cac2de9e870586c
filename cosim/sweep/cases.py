"""The cases of a sweep: the grid points (Cartesian product of the --vary grids, or one
parameter at a time around the base values) times the seed indices, the deterministic seed
value of each seed parameter, and the case ids (hashes) that make a sweep resumable."""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Vary:
    name: str          # instance.variable
    values: tuple      # the grid values, in order
    text: str          # as given


def seed_value(param: str, seed_index: int) -> int:
    """The deterministic seed given to `param` for seed index `seed_index`: a 31-bit positive
    integer from SHA-256 of 'param#index' (distinct per variable, stable everywhere)."""
    h = hashlib.sha256(f"{param}#{seed_index}".encode()).digest()
    return int.from_bytes(h[:8], "big") % (2**31 - 2) + 1


@dataclass(frozen=True)
class Case:
    id: str
    index: int
    seed_index: int
    group: str                      # varied parameter (one at a time), "base", or "grid"
    params: dict = field(hash=False)   # varied parameters: instance.variable -> value
    seeds: dict = field(hash=False)    # seed parameters: instance.variable -> value
    legacy_id: str | None = None       # its id in a sweep before the results form

    def sets(self) -> dict:
        return {**self.params, **self.seeds}

    def as_record(self) -> dict:
        return {"id": self.id, "index": self.index, "seed_index": self.seed_index,
                "group": self.group, "params": self.params, "seeds": self.seeds}


def _canon(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def case_id(fingerprint: dict, params: dict, seeds: dict, seed_index: int) -> str:
    payload = {"fingerprint": fingerprint, "params": params, "seeds": seeds,
               "seed_index": seed_index}
    return hashlib.sha256(_canon(payload).encode()).hexdigest()[:16]


def grid_points(varies: list[Vary], one_at_a_time: bool, base: dict) -> list[tuple[str, dict]]:
    """(group, {name: value}) for each grid point, in a deterministic order."""
    if not varies:
        return [("base", {})]
    if not one_at_a_time:
        names = [v.name for v in varies]
        return [("grid", dict(zip(names, combo, strict=True)))
                for combo in itertools.product(*(v.values for v in varies))]
    points = [("base", {v.name: base[v.name] for v in varies})]
    seen = [points[0][1]]
    for v in varies:
        for val in v.values:
            p = {**points[0][1], v.name: val}
            if p not in seen:
                seen.append(p)
                points.append((v.name, p))
    return points


def expand(varies: list[Vary], n_seeds: int, seed_params: list[str], fingerprint: dict,
           one_at_a_time: bool = False, base: dict | None = None,
           legacy: dict | None = None) -> list[Case]:
    """All cases: seed index outer, grid point inner (an interrupted sweep then holds every
    point with about the same number of seeds). legacy: the fingerprint of older sweeps,
    whose case ids a resume still finds (Case.legacy_id)."""
    points = grid_points(varies, one_at_a_time, base or {})
    cases = []
    for s in range(n_seeds):
        seeds = {p: seed_value(p, s) for p in seed_params}
        for group, params in points:
            cid = case_id(fingerprint, params, seeds, s)
            old = case_id(legacy, params, seeds, s) if legacy is not None else None
            cases.append(Case(cid, len(cases), s, group, dict(params), seeds, old))
    return cases
