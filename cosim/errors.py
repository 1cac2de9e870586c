"""Exceptions and the exit codes they map to.

Exit codes (also documented in docs/master.md):
  0  success
  1  the run failed (an FMU returned discard/error/fatal, or the run was interrupted)
  2  bad input (scenario, FMU files, variables, command line)
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .fmi import STATUS_NAMES

EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2
ECHO_LIMIT = 120   # characters of an echoed value (a name, a string) in a message
PATH_LIMIT = 400   # ... of a file path or a JSON path
LINE_LIMIT = 1000  # ... of one line of a message (that may echo several values)


def shorten(value, limit: int = ECHO_LIMIT) -> str:
    """A value as a message echoes it: its text, cut in the middle to `limit` characters
    (a 100 MB parameter name must not become a 100 MB message)."""
    text = value if isinstance(value, str) else str(value)
    if len(text) <= limit:
        return text
    keep = max(limit - 30, 10)
    return f"{text[:keep // 2]}...[{len(text) - keep} characters cut]...{text[-(keep // 2):]}"


def shown(value, limit: int = ECHO_LIMIT) -> str:
    """repr() of a value, cut like shorten()."""
    return shorten(repr(value), limit)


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
        """One readable report: every part cut to a readable length (shorten)."""
        where = []
        if self.file:
            where.append(shorten(str(self.file), PATH_LIMIT))
        if self.json_path:
            where.append(shorten(self.json_path, PATH_LIMIT))
        loc = ": ".join(where)
        subject = ""
        fmu, var = shorten(self.fmu or ""), shorten(self.variable or "")
        if fmu and var:
            subject = f"{fmu}.{var}: "
        elif fmu:
            subject = f"{fmu}: "
        head = f"{self.severity}: " + (f"{loc}: " if loc else "")
        message = "\n".join(shorten(line, LINE_LIMIT) for line in self.message.split("\n"))
        return head + subject + message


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

    def __str__(self) -> str:       # the report as it is now (fields may be filled in later)
        return self.report()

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
    """SIGINT or SIGTERM stopped the run (function: the signal's name): between two steps,
    or after the last one while the results were being written (phase)."""

    phase: str = ""        # "" while stepping, else what was being done ("writing the plots")

    def report(self) -> str:
        if self.phase:
            return (f"interrupted by {self.function} while {self.phase} (every step done, "
                    f"t={self.time!r}): the results are kept under .incomplete names")
        return (f"interrupted by {self.function} at t={self.time!r} (step {self.step}): "
                "stopped between two steps, the FMUs terminated")


@dataclass
class NonFiniteOutput(RunFailure):
    """An FMU output (recorded or connected) became NaN or infinite: the run stops there
    (instance: the FMU, function: the variable)."""

    value: float = float("nan")

    def report(self) -> str:
        return (f"run stopped: non-finite value {self.value!r} in {self.instance}."
                f"{self.function} at t={self.time!r} (step {self.step}); the rows up to it "
                "are kept")


@dataclass
class ResultsNotWritten(RunFailure):
    """Writing the results failed (a full disk, an I/O error): the run ends there."""

    directory: str = ""
    kept: str = ""          # what is on disk: "1234 complete rows in results.incomplete.csv"

    def report(self) -> str:
        return (f"cannot write the results in {self.directory}: {self.function}"
                + (f"; kept {self.kept}" if self.kept else ""))

