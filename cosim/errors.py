"""Exceptions and the exit codes they map to.

Exit codes (also documented in docs/master.md):
  0  success
  1  the run failed (an FMU returned discard/error/fatal, or the run was interrupted)
  2  bad input (scenario, FMU files, variables, command line)
"""

from __future__ import annotations

from dataclasses import dataclass, field

EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2


@dataclass
class Issue:
    """One problem found in the input, located as precisely as possible."""

    message: str
    file: str | None = None  # scenario file (or FMU file for FMU-level problems)
    json_path: str | None = None  # e.g. "$.connections[3].to"
    fmu: str | None = None  # instance name
    variable: str | None = None  # variable name inside the FMU
    severity: str = "error"  # "error" or "warning"

    def format(self) -> str:
        where = []
        if self.file:
            where.append(str(self.file))
        if self.json_path:
            where.append(self.json_path)
        loc = ": ".join(where)
        subject = ""
        if self.fmu and self.variable:
            subject = f"{self.fmu}.{self.variable}: "
        elif self.fmu:
            subject = f"{self.fmu}: "
        head = f"{self.severity}: " + (f"{loc}: " if loc else "")
        return head + subject + self.message


class CosimError(Exception):
    """Base class of all errors raised by the master."""

    exit_code = EXIT_BAD_INPUT


class BadInput(CosimError):
    """The input (scenario, FMUs, overrides) is wrong; nothing was stepped."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, issues: list[Issue] | Issue | str):
        if isinstance(issues, str):
            issues = [Issue(issues)]
        elif isinstance(issues, Issue):
            issues = [issues]
        self.issues = list(issues)
        super().__init__(self.report())

    def report(self) -> str:
        errors = [i for i in self.issues if i.severity == "error"]
        lines = [i.format() for i in self.issues]
        if len(errors) > 1:
            lines.append(f"{len(errors)} errors")
        return "\n".join(lines)


@dataclass
class RunFailure(CosimError):
    """An FMU call failed during the run (after the checks passed)."""

    instance: str
    function: str
    status: int
    time: float
    step: int
    log: list[str] = field(default_factory=list)
    exit_code = EXIT_RUN_FAILED

    def __post_init__(self):
        super().__init__(self.report())

    def report(self) -> str:
        name = STATUS_NAMES.get(self.status, str(self.status))
        msg = (
            f"run failed: {self.instance}: {self.function} returned {name} "
            f"at t={self.time!r} (step {self.step})"
        )
        if self.log:
            msg += "\n" + "\n".join(f"  [{self.instance}] {m}" for m in self.log)
        else:
            msg += "\n  (the FMU logged no message)"
        return msg


@dataclass
class RunInterrupted(RunFailure):
    """SIGINT or SIGTERM stopped the run between two steps (function: the signal's name)."""

    def report(self) -> str:
        return (f"interrupted by {self.function} at t={self.time!r} (step {self.step}): "
                "stopped between two steps, the FMUs terminated")


STATUS_NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
