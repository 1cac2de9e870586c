"""Recording at native speed, in bounded memory: the C writer (cosim/native/csvwrite.c) gives
the bytes of the Python writer (cosim/results.py format_rows), the rows of a run that streams
them live in a ring of rows, and what reads them back (metrics, plots, the API) gets the same
values.

Every comparison here is an equality by design: both writers must produce the same bytes (a
result file is the same whichever loop stepped), and a CSV of repr() reads back as the very
doubles written.
"""

from __future__ import annotations

import ctypes
import json
import os
import struct
from pathlib import Path

import numpy as np
import pytest
from helpers import chain

from cosim import native_loop, results, stepping
from cosim.api import check, run_checked_scenario
from cosim.plots import POINTS, _Panel
from cosim.stepping import Recording, StreamedRecording, grid_time, run_checked

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture(scope="module")
def lib():
    lib = native_loop.library()
    assert lib is not None, "the C library builds wherever the tests run (cc on PATH)"
    return lib


def c_repr(lib, xs: np.ndarray) -> list[str]:
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    buf = ctypes.create_string_buffer(32 * len(xs) + 1)
    n = lib.cosim_repr_many(xs.ctypes.data, len(xs), buf)
    return buf.raw[:n].decode().split("\n")[:-1]


def doubles() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(27)
    p10 = 10.0 ** np.arange(-30, 31)
    near = np.concatenate([p10, np.nextafter(p10, 0), np.nextafter(p10, np.inf)])
    switch = np.array([1e16, 1e-4, 1e-5, 9999999999999998.0, 1e15, 1e17, 0.0001000000000001,
                       0.00009999999999999999, 123.0, 1e22, 1e23])
    return {
        "bit patterns": rng.integers(0, 2**64, 200_000, dtype=np.uint64).view(np.float64),
        "normal": rng.standard_normal(100_000),
        "wide magnitudes": rng.uniform(-1, 1, 100_000) * 10.0 ** rng.integers(-30, 30, 100_000),
        "short decimals": np.array([float(f"{v:.{d}g}") for v, d in zip(
            rng.uniform(0, 1000, 50_000), rng.integers(1, 17, 50_000), strict=True)]),
        "integers as floats": np.arange(-50_000, 50_000, dtype=np.float64) * 7.0,
        "powers of two": np.ldexp(1.0, np.arange(-1074, 1024)),
        # each binade [2^E, 2^(E+1)) of the fast path's shifts (54 - E = 3 .. 127) and a few
        # beyond, 500 doubles each
        "each binade": np.ldexp(rng.uniform(1, 2, (136, 500)),
                                np.arange(-76, 60)[:, None]).ravel(),
        "subnormals": np.concatenate([rng.integers(1, 2**52, 20_000, dtype=np.uint64),
                                      np.array([1, 2, 3, 2**52 - 1], dtype=np.uint64)]
                                     ).view(np.float64),
        "1e-300 .. 1e300": np.array([1e300, -1e300, 1e-300, -1e-300, 1.7976931348623157e308,
                                     2.2250738585072014e-308, 5e-324]),
        "switch points": np.concatenate([switch, -switch, near, -near]),
        "specials": np.array([0.0, -0.0, np.inf, -np.inf, np.nan,
                              struct.unpack("<d", struct.pack("<Q", 0xFFF8000000000001))[0]]),
    }


@pytest.mark.parametrize("name", list(doubles()))
def test_c_repr_is_pythons_repr(lib, name):
    xs = doubles()[name]
    assert c_repr(lib, xs) == [repr(x) for x in xs.tolist()]


def test_c_rows_of_every_fmi_type_are_the_python_writers(lib, tmp_path):
    """One recording with a column of each value kind (extremes included) through both
    writers, over a ring that wraps (rows 5.. of a 4-row ring)."""
    rng = np.random.default_rng(3)
    kinds = {"Real": np.float64, "Float32": np.float32, "Int8": np.int8, "UInt8": np.uint8,
             "Int16": np.int16, "UInt16": np.uint16, "Integer": np.int32, "UInt32": np.uint32,
             "Int64": np.int64, "UInt64": np.uint64}
    ring, first, n = 4, 5, 4
    cols = (native_loop.CsvColumn * len(kinds))()
    keep, values, exact, types = [], np.empty((n, len(kinds))), {}, []
    for j, (K, dt) in enumerate(kinds.items()):
        if np.issubdtype(dt, np.integer):
            info = np.iinfo(dt)
            col = np.array([info.min, info.max, 0, rng.integers(info.min, info.max, dtype=dt)],
                           dtype=dt)
        else:
            col = np.array([np.finfo(dt).max, np.finfo(dt).tiny, -0.0, rng.standard_normal()],
                           dtype=dt)
        arr = np.zeros((ring, 3), dtype=dt)            # the column at index 1 of each row
        arr[np.arange(first, first + n) % ring, 1] = col
        keep.append(arr)
        cols[j].base, cols[j].row_bytes = arr.ctypes.data, arr.strides[0]
        cols[j].offset, cols[j].type = arr.itemsize, native_loop.CSV_TYPE[
            np.ctypeslib.as_ctypes_type(dt)]
        values[:, j] = col.astype(np.float64)
        if K in ("Int64", "UInt64"):
            exact[j] = col
        types.append({"Integer": "Int32"}.get(K, K))
    start, h, dec = 0.25, 1e-3, 3
    steps = np.arange(first, first + n, dtype=np.int64) * dec
    rec = Recording(steps, grid_time(start, h, steps), list(kinds), [None] * len(kinds),
                    types, values, exact)
    path = tmp_path / "rows.csv"
    fd = os.open(path, os.O_WRONLY | os.O_CREAT, 0o644)
    done = ctypes.c_longlong()
    try:
        assert lib.cosim_csv_rows(fd, cols, len(kinds), first, n, ring, dec, start, h,
                                  ctypes.byref(done)) == 0
    finally:
        os.close(fd)
    assert done.value == n
    assert path.read_bytes() == results.format_rows(rec).encode()


def paper_doc(native_fmus, **experiment) -> dict:
    doc = json.loads((SCENARIOS / "paper_takeoff_hover_landing.json").read_text())
    for inst, model in (("controller", "FalseGapController"), ("plant", "MaglevPlanarMotor"),
                        ("estimator", "PowerEstimator")):
        doc["fmus"][inst]["path"] = str(native_fmus[model])
    doc["outputs"]["plots"] = []
    doc["experiment"].update(experiment)
    return doc


def test_the_paper_runs_csv_is_the_python_writers_bytes(native_fmus, tmp_path):
    """The whole paper run (100 001 rows, every step): the file the C loop's writer streamed
    against format_csv of the same run kept in memory; the metrics from the file equal
    those from memory."""
    ck = check(paper_doc(native_fmus))
    res = run_checked_scenario(ck, outdir=tmp_path / "o", plots=False)
    assert res.complete and res.summary["master"]["loop"] == "c"
    assert isinstance(res.recording, StreamedRecording)
    mem = run_checked(ck)                                # no sink: the whole run in memory
    csv = (tmp_path / "o" / ck.scenario.results_file).read_bytes()
    assert csv == results.format_csv(mem.recording).encode()
    assert res.recording.n_rows == 100_001 == mem.recording.n_rows
    assert np.array_equal(res.time, mem.recording.time)
    assert np.array_equal(res.values, mem.recording.values)
    from validation.sweep_metrics import paper_run
    assert res.summary["metrics"] == json.loads(json.dumps(paper_run(
        type(res)(True, mem.recording, {}, ck)), default=float))


@pytest.mark.parametrize("loop", ["c", "python"])
def test_a_small_ring_streams_every_row_once(native_fmus, tmp_path, monkeypatch, loop):
    """A ring of 64 rows (the floor) wraps hundreds of times in 0.05 s of the paper run:
    the file still holds every row once, in order, the same bytes with either loop."""
    monkeypatch.setattr(stepping, "RING_BYTES", 1)
    monkeypatch.setenv("COSIM_LOOP", loop)
    monkeypatch.setattr(native_loop, "_cached", {})
    ck = check(paper_doc(native_fmus, stop=0.05))
    res = run_checked_scenario(ck, outdir=tmp_path / loop, plots=False)
    assert res.summary["master"]["loop"] == loop and res.summary["rows"] == 5001
    mem = run_checked(ck)
    csv = (tmp_path / loop / ck.scenario.results_file).read_bytes()
    assert csv == results.format_csv(mem.recording).encode()
    for j, name in enumerate(res.columns):
        assert np.array_equal(res[name], mem.recording.values[:, j]), name


def test_rows_before_is_searchsorted_on_the_grid():
    rec = StreamedRecording(["x"], [None], ["Real"], 1001, 0.0, 1e-5, 3, {})
    t = rec.time
    for v in (0.0, 1e-5, 3e-5, 0.0150, 0.01500001, t[500], np.nextafter(t[500], 1), 1.0):
        assert rec.rows_before(v) == int(np.searchsorted(t, v, side="left"))


def test_a_long_panel_keeps_each_buckets_first_extremes_and_last():
    """A panel of 10 POINTS rows fed in odd blocks: each bucket of 10 rows leaves its
    first, lowest, highest and last point; a short panel keeps every row."""
    rng = np.random.default_rng(5)
    n = 10 * POINTS
    t, y = np.arange(n) * 0.1, rng.standard_normal((n, 1))
    panel = _Panel(0, n, [0])
    for a in range(0, n, 777):
        panel.feed(a, t[a:a + 777], y[a:a + 777])
    pt, py = panel.series(0)
    assert len(pt) == 4 * POINTS
    buckets = y[:, 0].reshape(POINTS, 10)
    got = py.reshape(POINTS, 4)
    # in row order: the first row, the lowest and highest (either order), the last row
    assert np.array_equal(got[:, 0], buckets[:, 0]) and np.array_equal(got[:, 3], buckets[:, 9])
    assert np.array_equal(got.min(axis=1), buckets.min(axis=1))
    assert np.array_equal(got.max(axis=1), buckets.max(axis=1))
    assert np.array_equal(pt[::4], t[::10]) and np.array_equal(pt[3::4], t[9::10])
    short = _Panel(10, 20, [0])
    short.feed(0, t[:100], y[:100])
    st, sy = short.series(0)
    assert np.array_equal(st, t[10:20]) and np.array_equal(sy, y[10:20, 0])


def test_the_master_test_chain_streams_like_it_keeps(master_scenario, tmp_path):
    ck = check(master_scenario(chain(decimation=3)))
    res = run_checked_scenario(ck, outdir=tmp_path / "o", plots=False)
    mem = run_checked(ck)
    assert (tmp_path / "o" / "results.csv").read_bytes() == \
        results.format_csv(mem.recording).encode()
    assert np.array_equal(res.values, mem.recording.values)


def test_a_parquet_results_file_holds_the_csvs_columns_and_units(native_fmus, tmp_path):
    """outputs.file '*.parquet': the same columns as the CSV (typed: Reals float64, the
    integers int64), the units in the schema, and metrics and plots read from it."""
    from cosim.parquet import read_parquet

    doc = paper_doc(native_fmus, stop=0.05)
    doc["outputs"]["file"] = "paper.parquet"
    doc["outputs"]["plots"] = [{"file": "z.png", "variables": ["plant.z", "plant.vz"],
                                "zoom": [{"start": 0.01, "stop": 0.02}]}]
    ck = check(doc)
    res = run_checked_scenario(ck, outdir=tmp_path / "o")
    mem = run_checked(ck)
    assert res.complete and res.files["results"] == "paper.parquet"
    names, units, cols = read_parquet(tmp_path / "o" / "paper.parquet")
    assert names == ["time", *mem.recording.columns]
    assert units == {"time": "s"} | dict(zip(mem.recording.columns,
                                             [u or "" for u in mem.recording.units],
                                             strict=True))
    assert np.array_equal(cols["time"], mem.recording.time)
    for j, name in enumerate(mem.recording.columns):
        assert np.array_equal(cols[name], mem.recording.values[:, j]), name
        assert np.array_equal(res[name], mem.recording.values[:, j]), name
    assert cols["controller.mode"].dtype == np.int64 and cols["plant.z"].dtype == np.float64
    from validation.sweep_metrics import paper_run
    expected = paper_run(type(res)(True, mem.recording, {}, ck))      # from memory
    assert json.dumps(res.summary["metrics"]) == json.dumps(expected, default=float)
    assert (tmp_path / "o" / "z.png").stat().st_size > 10_000


def test_parquet_without_pyarrow_is_a_clear_exit_2(native_fmus, tmp_path, monkeypatch,
                                                   capsys):
    import sys

    from cosim.cli import main

    doc = paper_doc(native_fmus, stop=0.01)
    doc["outputs"]["file"] = "paper.parquet"
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    monkeypatch.setitem(sys.modules, "pyarrow", None)        # import pyarrow fails
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    assert main(["run", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "needs pyarrow, which is not installed: pip install pyarrow" in err
    assert "$.outputs.file" in err and not (tmp_path / "o" / "paper.incomplete.parquet").exists()


def test_64_bit_integers_read_back_exactly_from_a_streamed_run(fmi3_test_fmus, tmp_path,
                                                                monkeypatch):
    """FMI 3 Int64/UInt64 at their extremes (beyond float64's 2**53) and a Float32 through
    the ring, the C writer and the reader: exact integers, repr of the float32's double."""
    monkeypatch.setattr(stepping, "RING_BYTES", 1)               # 64 rows < the run's 101
    values = {"Float32": 0.1, "Int64": -2**63 + 1, "UInt64": 2**64 - 1, "UInt32": 2**32 - 1}
    doc = {"format": "1.0",
           "fmus": {"a": {"path": str(fmi3_test_fmus["Feedthrough"]), "parameters": {
               f"{t}_input": v for t, v in values.items()}}},
           "experiment": {"stop": 10.0, "step": 0.1, "unconnected_inputs": "use-start"},
           "outputs": {"variables": [f"a.{t}_output" for t in values]}}
    res = run_checked_scenario(check(doc), outdir=tmp_path, plots=False)
    rec = res.recording
    assert isinstance(rec, StreamedRecording) and rec.n_rows == 101
    exact = rec.exact
    assert sorted(exact) == [1, 2]
    assert exact[1].dtype == np.int64 and set(exact[1].tolist()) == {-2**63 + 1}
    assert exact[2].dtype == np.uint64 and set(exact[2].tolist()) == {2**64 - 1}
    assert set(res["a.Float32_output"].tolist()) == {float(np.float32(0.1))}
    assert set(res["a.UInt32_output"].tolist()) == {float(2**32 - 1)}
