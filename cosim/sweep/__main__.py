"""`python -m cosim.sweep [--worker]`: one sweep case in this process, or a long-lived worker's
loop (cosim/sweep/case.py; the sweeps start these processes)."""

import sys

from .case import main

sys.exit(main())
