"""Our SSP and our FMUs (both flavours) in OSP's libcosim (PyPI libcosimpy), a third
independent master beside ecos. libcosim steps Jacobi with its time as integer nanoseconds
and the step passed as a difference of doubles (t_{k+1} - t_k), which differs from h in the
last bits: z(t) is compared with `cosim run --algorithm jacobi` within 1e-15 m, a thousand
times what that rounding gives over the run (seen: 7e-18 m) and a million times below the
0.1 um that the validation resolves. Errors off, so that each run is deterministic.

libcosimpy 0.0.6 ignores FMI 2 Enumeration variables (it drops them from the FMU's variables,
and their parameter values with them), so the scenarios here keep the Enumeration parameters
at the FMUs' start values and turn the errors off through Real ones.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim.api import check, run_scenario
from cosim.ssp.export import export_ssp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import paper_docs  # noqa: E402
from interop_libcosim import run_libcosim  # noqa: E402
from tolerances import STATE_ULPS, assert_close_rel  # noqa: E402

STOP, H = 0.2, 1e-5
N = round(STOP / H)


def short_paper(fmus) -> dict:
    """The paper scenario to STOP s, errors off: amp_err = 0 and, error_model staying the
    FMU's "paper" (libcosim cannot set it), power_err = 0 (an exact P_z, as "none" gives)."""
    doc = paper_docs.short_paper(fmus, stop=STOP,
                                 outputs={"variables": ["plant.z", "estimator.P_z"]})
    doc["fmus"]["plant"]["parameters"]["amp_err"] = 0.0
    doc["fmus"]["estimator"]["parameters"]["power_err"] = 0.0
    return doc


VARIABLES = r'''
import json, sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_ssp_file(sys.argv[1], step_size=10000)
print(json.dumps({i.name.decode(): sorted(v.name.decode() for v in ex.slave_variables(i.index))
                  for i in ex.slave_infos()}))
'''


def test_libcosim_ignores_fmi2_enumeration_variables(native_fmus, tmp_path):
    """libcosimpy 0.0.6 loads our SSP (Enumeration connectors as ssc:Integer: it aborts on
    ssc:Enumeration) but leaves out every FMI 2 Enumeration variable ("FMI 2.0 Enumeration
    variable type not supported, variable ... will be ignored"), every other one kept: a
    scenario's Enumeration values do not reach the FMUs there. When a libcosim that sets them
    reaches PyPI this test fails: then let the test above set error_model = "none"."""
    ck = check(short_paper(native_fmus))
    files = export_ssp(ck, tmp_path / "system.ssp")
    p = subprocess.run([sys.executable, "-c", VARIABLES, files["ssp"]], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    got = json.loads(p.stdout)
    enumerations = set()
    for inst, info in ck.infos.items():
        names = {v.name for v in info.variables.values()}
        enums = {v.name for v in info.variables.values() if v.type == "Enumeration"}
        assert set(got[inst]) == names - enums, inst
        enumerations |= {f"{inst}.{n}" for n in enums}
    assert {"plant.amplifier", "estimator.error_model"} <= enumerations


@pytest.mark.parametrize("flavour", ["native", "python"])
def test_libcosim_runs_our_ssp_like_cosim_jacobi(request, flavour, tmp_path):
    fmus = request.getfixturevalue(f"{flavour}_fmus")
    doc = short_paper(fmus)
    ck = check(doc)
    ref = run_scenario(doc, plots=False)
    files = export_ssp(ck, tmp_path / "system.ssp")
    events = [(e.step, f"{e.instance}.{e.var.name}", e.value) for e in ck.events]
    r = run_libcosim(files["ssp"], H, N, events, record=["plant.z", "estimator.P_z"],
                     tmp=tmp_path)
    got = np.array(r["rows"])
    assert got.shape == (N + 1, 2)
    # not bit for bit (libcosim sums its own time, which the FMUs see): the state within
    # STATE_ULPS of the rise; P_z = P_elec - P_R is the ~1 W remainder of ~86 W (100 W
    # scale), and it follows the state's speed: STATE_ULPS of that scale
    assert_close_rel(got[:, 0], ref["plant.z"], STATE_ULPS, what="plant.z")
    assert_close_rel(got[:, 1], ref["estimator.P_z"], STATE_ULPS, 100.0, "estimator.P_z")
    assert ref["plant.z"].max() == pytest.approx(1e-3, rel=1e-2) and ref["plant.z"][-1] == 0
