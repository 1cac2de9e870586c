"""Generic FMI 2.0 / 3.0 co-simulation master (fixed step, Gauss-Seidel / Jacobi).

Public API: run_scenario, check, load_scenario, RunResult, BadInput, RunFailure.
See docs/master.md.
"""

__version__ = "0.1.0"

from .api import RunResult, check, run_checked_scenario, run_scenario  # noqa: E402
from .errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_RUN_FAILED, BadInput, CosimError, RunFailure  # noqa: E402
from .scenario import Overrides, load_scenario, schema  # noqa: E402

__all__ = [
    "BadInput",
    "CosimError",
    "EXIT_BAD_INPUT",
    "EXIT_OK",
    "EXIT_RUN_FAILED",
    "Overrides",
    "RunFailure",
    "RunResult",
    "check",
    "load_scenario",
    "run_checked_scenario",
    "run_scenario",
    "schema",
]
