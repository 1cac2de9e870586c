"""The FMI status rules of a run, as the Master applies them to every call that returns
non-OK (both executors report to these methods).

Statuses as FMI 2.0 says: fmi2Warning is logged and the run goes on; fmi2Discard from
fmi2DoStep with fmi2GetBooleanStatus(fmi2Terminated) true ends the run cleanly (the FMU asked
for it: Terminated): at t_k, or at t_k+1 when the FMU took that step (lastSuccessfulTime at
t_k + h): the step's remaining calls are made and the row at t_k+1 is recorded, as FMPy keeps
it; any other Discard, fmi2Error, fmi2Fatal and fmi2Pending (no
asynchronous steps here) stop it with a RunFailure carrying the FMU's recent log messages.

FMI 3.0 FMUs run in the same plan (mixed with FMI 2 ones or not): the same statuses, and
fmi3DoStep's out-flags: terminateSimulation ends the run cleanly like fmi2Terminated (the
step taken when the status is OK or Warning, or lastSuccessfulTime is at t_k + h),
earlyReturn (never allowed: earlyReturnAllowed = false) is a RunFailure, eventHandlingNeeded
(eventModeUsed = false) is logged once per instance and stepping goes on.
"""

from __future__ import annotations

import ctypes
import logging
from dataclasses import dataclass

from . import native_loop
from .errors import RunFailure
from .fmi import DISCARD, OK, PENDING, STATUS_NAMES, WARNING
from .fmu import Instance

log = logging.getLogger("cosim")

WARN_LOG_LIMIT = 10  # master-side warning lines per instance
FMI2_TERMINATED, FMI2_LAST_SUCCESSFUL_TIME = 3, 2   # fmi2StatusKind
FMI2_REASON = "fmi2DoStep returned Discard with fmi2Terminated = true"
# a terminating step counts as taken when lastSuccessfulTime is t_k + h within this many steps:
# an FMU that sums its own time carries rounding far below it, one that stopped inside the
# step stopped at least one of its internal steps short
STEP_REACHED_TOL = 1e-6


@dataclass
class Terminated(Exception):
    """An FMU asked to end the simulation (fmi2Discard from fmi2DoStep, fmi2Terminated)."""

    instance: str
    time: float          # t_k: the last grid point every FMU reached
    step: int
    last_successful_time: float | None
    reason: str = FMI2_REASON
    reached: bool = False   # the FMU took its step to t_k + h (the master completes the step)

    def __str__(self):
        return (f"{self.instance} ended the simulation at t={self.time!r} (step {self.step}): "
                f"{self.reason}")


class StatusRules:
    """What a non-OK status or an fmi3DoStep out-flag means for the run: a logged warning,
    a clean end (Terminated) or a RunFailure. Mixed into Master, whose sc, instances,
    warnings, _warn_count and _event_requests it reads and fills."""

    def _status(self, st: int, inst: str, fname: str, k: int):
        """Called only when a call returned non-OK. Warnings are logged; worse raises."""
        t = self.sc.start + k * self.sc.step
        inst_obj = self.instances.get(inst)
        if st == WARNING:
            n = self._warn_count.get(inst, 0) + 1
            self._warn_count[inst] = n
            text = f"{inst}: {fname} returned Warning at t={t!r} (step {k})"
            if n <= WARN_LOG_LIMIT:
                log.warning(text)
                if len(self.warnings) < 100:
                    self.warnings.append(text)
            elif n == WARN_LOG_LIMIT + 1:
                log.warning("%s: further warnings are counted, not shown", inst)
            return
        msgs = inst_obj.failure_messages() if inst_obj else []
        if st == DISCARD and fname == "fmi2DoStep" and inst_obj is not None:
            if self._asks_to_terminate(inst_obj):
                last = self._last_successful_time(inst_obj)
                raise Terminated(inst, t, k, last, reached=self._reached(k, last))
            msgs = msgs + ["(fmi2Discard from fmi2DoStep without fmi2Terminated: the FMU could "
                           "not take the step; cosim does not retry or shorten steps)"]
        elif st == PENDING:
            msgs = msgs + ["(fmi2Pending: asynchronous steps are not supported; cosim calls "
                           "fmi2DoStep synchronously and never asked for one)"]
        elif st == DISCARD and fname == "fmi3DoStep":
            msgs = msgs + ["(fmi3DoStep returned Discard without terminateSimulation: the FMU "
                           "could not take the step; cosim does not retry or shorten steps)"]
        raise RunFailure(inst, fname, st, t, k, msgs)

    def _flagged(self, st: int, inst: str, k: int, flags: int, last: float):
        """An fmi3DoStep at step k set terminateSimulation (flags & 1) or earlyReturn (2)
        with status st <= Discard. Always raises."""
        t = self.sc.start + k * self.sc.step
        if st == WARNING:
            self._status(WARNING, inst, "fmi3DoStep", k)
        if flags & native_loop.FLAG_TERMINATE:
            raise Terminated(inst, t, k, last, "fmi3DoStep returned terminateSimulation = true"
                             + (f" (status {STATUS_NAMES[st]})" if st else ""),
                             reached=st <= WARNING or self._reached(k, last))
        inst_obj = self.instances.get(inst)
        msgs = inst_obj.failure_messages() if inst_obj else []
        raise RunFailure(inst, "fmi3DoStep [earlyReturn = true]", st, t, k, msgs + [
            f"(fmi3DoStep returned earlyReturn = true, lastSuccessfulTime = {last!r}: cosim "
            "instantiates FMI 3 FMUs with earlyReturnAllowed = false and does not handle early "
            "returns)"])

    def _event_request(self, inst: str, k: int):
        """fmi3DoStep returned eventHandlingNeeded = true: logged once per instance (cosim
        instantiates with eventModeUsed = false, so the FMU handles its events itself)."""
        if inst not in self._event_requests:
            self._event_requests.add(inst)
            t = self.sc.start + k * self.sc.step
            text = (f"{inst}: fmi3DoStep returned eventHandlingNeeded = true at t={t!r} "
                    f"(step {k}); cosim does not use event mode (eventModeUsed = false), so it "
                    "goes on stepping (further requests of this FMU are not shown)")
            log.warning(text)
            if len(self.warnings) < 100:
                self.warnings.append(text)

    def _reached(self, k: int, last: float | None) -> bool:
        """lastSuccessfulTime `last` is the end of step k, t_k + h."""
        h = self.sc.step
        return last is not None and abs(last - (self.sc.start + (k + 1) * h)) <= \
            STEP_REACHED_TOL * h


    @staticmethod
    def _asks_to_terminate(inst: Instance) -> bool:
        flag = ctypes.c_int(0)
        st = inst.raw("fmi2GetBooleanStatus")(inst.component, FMI2_TERMINATED,
                                               ctypes.byref(flag))
        return st == OK and bool(flag.value)

    @staticmethod
    def _last_successful_time(inst: Instance) -> float | None:
        t = ctypes.c_double(0.0)
        st = inst.raw("fmi2GetRealStatus")(inst.component, FMI2_LAST_SUCCESSFUL_TIME,
                                            ctypes.byref(t))
        return t.value if st == OK else None

    def _step3_status(self, st: int, inst: str, k: int, event: bool, terminate: bool,
                      early: bool, last: float):
        """After an fmi3DoStep that returned non-OK or set a flag (the Python loop)."""
        if event and st <= WARNING:
            self._event_request(inst, k)
        if (terminate or early) and st <= DISCARD:
            self._flagged(st, inst, k, (native_loop.FLAG_TERMINATE if terminate else 0)
                          | (native_loop.FLAG_EARLY_RETURN if early else 0), last)
        if st:
            self._status(st, inst, "fmi3DoStep", k)


__all__ = ["StatusRules", "Terminated", "STEP_REACHED_TOL"]
