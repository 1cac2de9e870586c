"""The constants the C mirror shares with src/maglev (REST_SPEED, LCP_TOL, T_REF, the ADC
limits, the random stream numbers, ...) are declared once, in src/maglev, and generated into
models/native/src/constants.h by models/build_native.py: the committed header is what the
generator writes from today's declarations, no other C file defines one of them, and C reads
every value back as the same double (compiled and printed bit for bit)."""

from __future__ import annotations

import re
import subprocess

from models.build_native import CONSTANTS_HEADER, NATIVE, constants_header

DEFINED = re.compile(r"^#define (\w+) (\S+)", re.M)


def shared() -> dict[str, str]:
    """C name -> its value as the header writes it"""
    return dict(DEFINED.findall(CONSTANTS_HEADER.read_text()))


def test_header_is_what_the_generator_writes():
    assert CONSTANTS_HEADER.read_text() == constants_header(), \
        "constants.h is stale: run `python -m models.build_native --constants`"


def test_no_other_c_file_defines_a_shared_constant():
    names = set(shared()) - {"CONSTANTS_H"}
    assert {"REST_SPEED", "LCP_TOL", "T_REF", "ADC_BITS_MAX", "STREAM_AMPLIFIER",
            "OBS_IDLE", "OBS_RELEASE"} <= names
    for f in sorted(NATIVE.rglob("*.[ch]")):
        if f == CONSTANTS_HEADER:
            continue
        text = f.read_text()
        for name in names:
            assert not re.search(rf"(#define\s+{name}\b|\b{name}\s*=[^=])", text), \
                f"{f.relative_to(NATIVE)} defines {name} (constants.h has it from src/maglev)"


def test_c_reads_every_value_as_python_declares_it(tmp_path):
    import importlib

    from models.build_native import SHARED, SHARED_SPREAD

    want = {}
    for module, names in SHARED:
        mod = importlib.import_module(f"maglev.{module}")
        for name in names:
            value = getattr(mod, name)
            spread = SHARED_SPREAD.get(name)
            if spread is None:
                want[name] = value
            elif isinstance(spread, list):
                want |= dict(zip(spread, value, strict=True))
            else:
                want |= {spread(k): v for k, v in value.items()}
    prints = "\n".join(f'    printf("%a\\n", (double)({n}));' for n in want)
    src = tmp_path / "values.c"
    src.write_text(f'#include <stdio.h>\n#include "constants.h"\nint main(void) {{\n{prints}\n'
                   "    return 0;\n}\n")
    exe = tmp_path / "values"
    subprocess.run(["gcc", "-std=c99", f"-I{CONSTANTS_HEADER.parent}", str(src), "-o", str(exe)],
                   check=True)
    got = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    # exact by design: the header writes repr(), the shortest text that reads back the same
    assert {n: float.fromhex(g) for n, g in zip(want, got, strict=True)} == \
        {n: float(v) for n, v in want.items()}
