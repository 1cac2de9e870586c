"""maglev.metrics.Scan and the sweep metrics read in blocks: the figures of the whole-array
functions, to the bit (the same values through the same numpy operations, in the same order),
on the paper run and on a hover longer than the fit window (there the frequency comes from
the window)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from paper_docs import short_paper

from cosim.api import check, run_checked_scenario
from maglev import metrics
from maglev.controller import DESCENDING, HOVERING, LANDED, RISING
from validation import sweep_metrics

Z_CE = 1e-3                  # the paper scenario's


def test_pairwise_sum_is_numpys_sum_of_the_whole_array():
    """Exact: numpy's own sums of the same ranges of its pairwise tree, joined in its order.
    The sizes straddle numpy's 128-value block and the ranges summed at once."""
    rng = np.random.default_rng(7)
    for n in (0, 1, 7, 8, 129, 1000, 8193, 65537, 300_001):
        x = 1e-3 + 1e-6 * rng.standard_normal(n)
        for most in (128, 1000, 1 << 16):
            acc, a = metrics.PairwiseSum(n, most), 0
            while a < n:
                k = int(rng.integers(1, 70_000))
                acc.feed(x[a:a + k])
                a += k
            assert acc.value == x.sum(), (n, most)


def columns(res) -> dict[str, np.ndarray]:
    names = ["plant.z", "controller.mode", "plant.v_impact", "plant.contact"]
    return {"time": res.time} | {n: res[n] for n in names}


def scan_in_blocks(c: dict, rows: int, fit_window: float = metrics.HOVER_FIT_WINDOW):
    scan = metrics.Scan(fit_window)
    for a in range(0, len(c["time"]), rows):
        scan.feed(*(c[n][a:a + rows] for n in ("time", "plant.z", "controller.mode",
                                               "plant.v_impact", "plant.contact")))
    if scan.needs_hover_pass:
        for a in range(0, len(c["time"]), rows):
            scan.feed_hover(c["plant.z"][a:a + rows])
    return scan


def whole(c: dict) -> dict:
    """What the whole-array functions of maglev.metrics give."""
    t, z, mode = c["time"], c["plant.z"], c["controller.mode"]
    first = {after: metrics.switch_index(mode, before, after)
             for before, after in ((RISING, HOVERING), (DESCENDING, LANDED))}
    return {"hover": metrics.hover(t, z, mode, Z_CE, strict=False),
            "landing": metrics.landing(t, z, mode, c["plant.v_impact"], c["plant.contact"]),
            "rise_start": metrics.start_time(t, mode, RISING),
            "descent_start": metrics.start_time(t, mode, DESCENDING),
            "hover_switch": float(t[first[HOVERING] - 1]),
            "first_landing": float(t[first[LANDED] - 1]),
            "last": (float(mode[-1]), float(z[-1]), float(c["plant.v_impact"][-1]))}


def scanned(scan: metrics.Scan) -> dict:
    return {"hover": scan.hover(Z_CE, strict=False), "landing": scan.landing(),
            "rise_start": scan.rise_start, "descent_start": scan.descent_start,
            "hover_switch": scan.hover_start[1], "first_landing": scan.first_landing[1],
            "last": scan.last}


def same(a, b) -> bool:
    """Equal to the bit, NaN included (a hover too short to fit gives NaN both ways)."""
    return json.dumps(a, default=float) == json.dumps(b, default=float)


@pytest.fixture(scope="module")
def short_run(native_fmus, tmp_path_factory):
    """0.2 s of the paper scenario, the landing command at 0.1 s: the hover switch (0.075 s),
    a 25 ms hover, the descent and the touchdowns; streamed to its CSV and read back."""
    res = run_checked_scenario(check(short_paper(native_fmus, algorithm="gauss-seidel")),
                               outdir=tmp_path_factory.mktemp("short"), plots=False)
    assert res.complete
    return res


@pytest.mark.parametrize("rows", [1, 7, 1000, 1 << 16])
def test_a_scan_in_blocks_gives_the_whole_array_figures(short_run, rows):
    c = columns(short_run)
    expected = whole(c)
    assert expected["landing"].switch_time > expected["hover"].switch_time > 0
    got = scanned(scan_in_blocks(c, rows))
    assert same(got, expected), (got, expected)


def test_the_sweep_metrics_of_the_streamed_run_are_the_whole_array_ones(short_run):
    w = whole(columns(short_run))
    h, ld = w["hover"], w["landing"]
    m = sweep_metrics.paper(short_run)
    assert same(m, {"landed": True, "touchdown_speed": ld.touchdown_speed,
                    "fall_height": ld.fall_height, "switch_dz": h.switch_height - Z_CE,
                    "ripple_low": h.ripple_low, "ripple_high": h.ripple_high,
                    "ripple": max(abs(h.ripple_low), abs(h.ripple_high)),
                    "hover_frequency": h.frequency}), m
    assert sweep_metrics.realism(short_run)["hover_mean"] == h.mean
    run = sweep_metrics.paper_run(short_run)
    assert run["hover switch at [s]"] == w["hover_switch"]
    assert run["landing switch at [s]"] == w["first_landing"]


def test_a_hover_longer_than_the_fit_window(native_fmus, tmp_path):
    """2.2 s of hover (fit window 2 s): everything but the frequency as from the whole
    arrays (the mean too, in the second pass); the frequency is the fit of the hover's first
    2 s, exactly, and within 2 % of the whole hover's fit: the fit's scatter over the seeds
    of `cosim validate` is 1 % on the paper's 0.8 s (6.58..6.64 Hz), less on 2 s."""
    doc = short_paper(native_fmus, stop=2.4, land=2.3, algorithm="gauss-seidel")
    res = run_checked_scenario(check(doc), outdir=tmp_path / "o", plots=False)
    assert res.complete
    c = columns(res)
    expected = whole(c)
    h = expected["hover"]
    got = sweep_metrics.paper(res)
    assert same({k: v for k, v in got.items() if k != "hover_frequency"},
                {"landed": True, "touchdown_speed": expected["landing"].touchdown_speed,
                 "fall_height": expected["landing"].fall_height,
                 "switch_dz": h.switch_height - Z_CE, "ripple_low": h.ripple_low,
                 "ripple_high": h.ripple_high,
                 "ripple": max(abs(h.ripple_low), abs(h.ripple_high))}), got
    assert sweep_metrics.realism(res)["hover_mean"] == h.mean
    times = {k: v[0] for k, v in sweep_metrics.switches(res).items()}
    assert times == {"hover": expected["hover_switch"], "landing": expected["first_landing"]}
    t, z, mode = c["time"], c["plant.z"], c["controller.mode"]
    k0 = metrics.switch_index(mode, RISING, HOVERING)
    k1 = metrics.switch_index(mode, HOVERING, DESCENDING, k0)
    cut = k0 + int(np.flatnonzero(t[k0:k1] - t[k0 - 1] > metrics.HOVER_FIT_WINDOW)[0])
    assert t[k1] - t[k0] > metrics.HOVER_FIT_WINDOW
    assert got["hover_frequency"] == metrics.oscillation_frequency(t[k0:cut], z[k0:cut])
    assert math.isclose(got["hover_frequency"], h.frequency, rel_tol=0.02)
    for rows in (4096, 1 << 16):              # the Scan itself, in other blocks
        s = scan_in_blocks(c, rows)
        assert s.needs_hover_pass
        assert same(s.hover(Z_CE, strict=False), h._replace(frequency=got["hover_frequency"]))
        assert same(s.landing(), expected["landing"])


def test_run_result_blocks_are_the_columns_in_row_order(short_run):
    """RunResult.blocks of the streamed run (read back from its file) and of the same run kept
    in memory (sliced): the blocks joined are result[name] and result.time, exactly."""
    from cosim.api import RunResult
    from cosim.stepping import run_checked

    mem = RunResult(True, run_checked(short_run.checked).recording, {}, short_run.checked)
    names = ["controller.mode", "plant.z"]
    for res in (short_run, mem):
        parts = list(res.blocks(names, rows=3000))
        assert [len(t) for t, _ in parts] == [3000] * 6 + [2001]
        assert np.array_equal(np.concatenate([t for t, _ in parts]), res.time)
        for name in names:
            assert np.array_equal(np.concatenate([c[name] for _, c in parts]), res[name])
    with pytest.raises(KeyError, match="'plant.nothing' was not recorded"):
        next(short_run.blocks(["plant.nothing"]))
