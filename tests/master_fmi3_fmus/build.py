"""Build tests/master_fmi3_fmus/Flags3.c into Flags3.fmu (FMI 3.0 co-simulation, linux64):
the modelDescription written out here, stubs for the FMI 3 functions Flags3.c leaves out."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
TOKEN = "{8f3e5a52-0c1d-4b7e-9a11-f1a9c0de0003}"

MODEL_DESCRIPTION = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Flags3" instantiationToken="{TOKEN}"
  description="sets fmi3DoStep's out-flags or returns a status on request (master tests)"
  generationTool="tests/master_fmi3_fmus/build.py" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Flags3" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="Level">
      <Item name="low" value="1"/>
      <Item name="middle" value="2"/>
      <Item name="high" value="3"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"
      unit="s" description="simulation time"/>
    <Int32 name="flag" valueReference="1" causality="parameter" variability="fixed" start="0"
      description="what fmi3DoStep does from t_flag on (0: nothing; see Flags3.c)"/>
    <Float64 name="t_flag" valueReference="2" causality="parameter" variability="fixed"
      start="1" unit="s" description="steps starting at or after t_flag are flagged"/>
    <Float64 name="x" valueReference="3" causality="output" variability="continuous"
      unit="s" description="the time reached"/>
    <Int32 name="steps" valueReference="4" causality="output" variability="discrete"
      description="fmi3DoStep calls so far"/>
    <Boolean name="b_in" valueReference="5" causality="input" variability="discrete"
      start="false" description="a Boolean input"/>
    <Boolean name="b_out" valueReference="6" causality="output" variability="discrete"
      description="equals b_in"/>
    <Int32 name="k_in" valueReference="7" causality="input" variability="discrete"
      start="0" description="an Int32 input"/>
    <Int32 name="k_out" valueReference="8" causality="output" variability="discrete"
      description="equals k_in"/>
    <Enumeration name="e_in" valueReference="9" declaredType="Level" causality="input"
      variability="discrete" start="1" description="an Enumeration input"/>
    <Enumeration name="e_out" valueReference="10" declaredType="Level" causality="output"
      variability="discrete" description="equals e_in"/>
    <Int32 name="n_arr" valueReference="11" causality="structuralParameter" variability="fixed"
      start="3" description="length of arr (a structural parameter, never changed)"/>
    <Float64 name="arr" valueReference="12" causality="output" variability="discrete"
      description="an array output, its size a structural parameter: i + 1 + steps / 4">
      <Dimension valueReference="11"/>
    </Float64>
    <Int32 name="mat" valueReference="13" causality="output" variability="discrete"
      description="a 2 x 2 array output (row-major): 10 steps + 2 row + column">
      <Dimension start="2"/>
      <Dimension start="2"/>
    </Int32>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
    <Output valueReference="6"/>
    <Output valueReference="8"/>
    <Output valueReference="10"/>
    <Output valueReference="12"/>
    <Output valueReference="13"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
  </ModelStructure>
</fmiModelDescription>
"""


def _stubs(source: str, omit: tuple[str, ...] = ()) -> str:
    """A C file defining every fmi3 function fmpy loads that the source does not (but those
    in `omit`)."""
    from fmpy.fmi3 import FMU3Slave

    have = set(re.findall(r"\b(fmi3\w+)\s*\(", source))
    have |= {f"fmi3{m}" for m in re.findall(r"ACCESS\(fmi3(\w+)", source)}
    names = sorted(n for n in dir(FMU3Slave) if n.startswith("fmi3") and n not in have
                   and n not in omit)
    lines = ['#define EXPORT __attribute__((visibility("default")))']
    lines += [f"EXPORT int {n}(void) {{ return 3; }}" for n in names]
    return "\n".join(lines) + "\n"


def build(dest: Path, omit: tuple[str, ...] = ()) -> Path:
    """dest/Flags3.fmu; `omit`: stubs left out (a broken FMU whose library lacks them)."""
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        raise RuntimeError("no C compiler (gcc) found")
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    src = HERE / "Flags3.c"
    with tempfile.TemporaryDirectory(prefix="flags3_") as tmp:
        stubs = Path(tmp) / "stubs.c"
        stubs.write_text(_stubs(src.read_text(), omit))
        so = Path(tmp) / "Flags3.so"
        cmd = [gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-shared", "-fPIC",
               "-fvisibility=hidden", str(src), str(stubs), "-o", str(so)]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{res.stderr}")
        out = dest / "Flags3.fmu"
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", MODEL_DESCRIPTION)
            z.write(so, "binaries/x86_64-linux/Flags3.so")
            z.write(src, "sources/Flags3.c")
    return out
