"""The summary of one run (summary.json): what ran, how it ended, with what, where."""

from __future__ import annotations

import platform
from typing import TYPE_CHECKING

from . import __version__
from .errors import RunFailure

if TYPE_CHECKING:
    from .checks import Checked
    from .scenario import Scenario
    from .stepping import Outcome


def signal_name(signum) -> str | None:
    import signal

    return signal.Signals(signum).name if signum else None


def summary_of(sc: Scenario, ck: Checked, out: Outcome, files: dict, started: str) -> dict:
    fail = out.failure
    return {
        "complete": out.complete,
        "status": "ok" if out.complete else "failed",
        "error": str(fail) if fail else None,
        "failure": {
            "instance": fail.instance, "function": fail.function, "status": fail.status,
            "time": fail.time, "step": fail.step, "fmu_log": fail.log,
        } if isinstance(fail, RunFailure) else None,
        "scenario": sc.file,
        "scenario_sha256": sc.sha256,
        "effective_scenario_sha256": sc.effective_sha256,
        "overrides": {
            "set": {k: v for k, v in sc.overrides.set.items()},
            "fmu": dict(sc.overrides.fmu),
            "stop_time": sc.overrides.stop_time,
            "step": sc.overrides.step,
            "algorithm": sc.overrides.algorithm,
            "fmu_dir": sc.overrides.fmu_dir,
        },
        "interrupted_by": signal_name(out.signum),
        "ended_by": {
            "instance": out.ended_by.instance, "time": out.ended_by.time,
            "step": out.ended_by.step,
            "last_successful_time": out.ended_by.last_successful_time,
            "reason": out.ended_by.reason,
        } if out.ended_by is not None else None,
        "started": started,
        "wall_time_s": out.wall_time,
        "steps_total": out.n_steps,
        "steps_done": out.steps_done,
        "rows": out.recording.n_rows,
        "experiment": {"start": sc.start, "stop": sc.stop, "step": sc.step,
                       "algorithm": sc.algorithm, "order": ck.order,
                       "order_derived": ck.order_derived, "decimation": sc.decimation},
        "fmus": {name: {"path": str(info.path), "guid": info.guid, "model_name": info.model_name,
                        "fmi_version": info.fmi_version,
                        "generation_tool": info.generation_tool}
                 for name, info in ck.infos.items()},
        "connections": [{"from": f"{c.src}.{c.src_var.name}", "to": f"{c.dst}.{c.dst_var.name}",
                         "origin": c.origin, "pattern": c.pattern} for c in ck.connections],
        "events": [{"step": e.step, "time": e.time, "variable": f"{e.instance}.{e.var.name}",
                    "value": e.value} for e in ck.events],
        "columns": [{"name": "time", "unit": "s", "type": "Real"}] + [
            {"name": c, "unit": u, "type": t} for c, u, t in
            zip(out.recording.columns, out.recording.units, out.recording.types, strict=True)],
        "files": files,
        "warnings": [w.format() for w in ck.warnings] + out.warnings,
        "master": {"cosim": __version__, "python": platform.python_version(),
                   "platform": platform.platform(), "loop": out.loop},
    }


__all__ = ["signal_name", "summary_of"]
