"""An FMU's model description is parsed once per process while the file is unchanged (a sweep
worker's next case, a run after its check: FMPy's validation costs ~10 ms per FMU), and again
once the file changes."""

from __future__ import annotations

import shutil

from cosim.modeldesc import read_model_info


def test_an_unchanged_fmu_is_read_once_and_a_changed_one_again(master_fmus, tmp_path):
    path = tmp_path / "x.fmu"
    shutil.copyfile(master_fmus["Gain"], path)
    first = read_model_info(path)
    assert read_model_info(path) is first          # exact by design: the kept reading
    assert read_model_info(str(path)) is first     # the same path as a string
    shutil.copyfile(master_fmus["Ramp"], path)     # another FMU in the same file
    again = read_model_info(path)
    assert again is not first
    assert (first.model_name, again.model_name) == ("Gain", "Ramp")
