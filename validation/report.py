"""The validation table (terminal and Markdown) and figures that mirror the paper's."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from maglev.params import PAPER
from maglev.strategy import rise_power, run_time, top_height

from . import observer_cases
from .cases import GAPS, Row
from .tables import markdown_table


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def figures(traces: dict, outdir: Path) -> list[str]:
    plt = _plt()
    files = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(outdir / name, dpi=110)
        plt.close(fig)
        files.append(name)

    if "fig3" in traces:
        tr = traces["fig3"]
        fig, ax = plt.subplots(figsize=(8, 3.6))
        ax.plot(tr.t, tr["plant.z"] * 1e3, lw=1)
        ax.axhline(1.0, ls="--", c="g", lw=0.8, label="z_ce = 1 mm")
        ax.axhline(top_height(1e-3, PAPER.tau) * 1e3, ls=":", c="r", lw=0.8,
                   label="2.063 mm (equations)")
        ax.set(xlabel="t [s]", ylabel="z [mm]",
               title="Fig 3: naive desired-gap current from the start")
        ax.legend(loc="upper right", fontsize=8)
        save(fig, "fig3_naive.png")
    fig4 = [(z, traces[f"fig4_{z}"]) for z in GAPS if f"fig4_{z}" in traces]
    if fig4:
        fig, ax = plt.subplots(figsize=(8, 4.2))
        for z_ce, tr in fig4:
            rising = tr["controller.mode"] == 1
            z, P = tr["plant.z"][rising], tr["estimator.P_z"][rising]
            zz = np.linspace(0, z_ce, 400)
            ax.plot(zz * 1e3, rise_power(zz, z_ce, PAPER.tau, PAPER.m, PAPER.g), "k-", lw=0.8)
            step = max(1, len(z) // 60)
            ax.plot(z[::step] * 1e3, P[::step], "o", ms=3, label=f"z_ce = {z_ce * 1e3:g} mm")
        ax.set(xlabel="z [mm]", ylabel="P_z [W]",
               title="Fig 4: estimator P_z while rising (dots) and Eq 26 (lines)")
        ax.legend(fontsize=8)
        save(fig, "fig4_power.png")
    if "paper" in traces:
        tr = traces["paper"]
        fig, ax = plt.subplots(figsize=(8, 3.6))
        ax.plot(tr.t, tr["plant.z"] * 1e3, lw=1)
        ax.set(xlabel="t [s]", ylabel="z [mm]",
               title="Fig 6: takeoff, 0.8 s hover, landing (paper errors, 10 us)")
        save(fig, "fig6_height.png")
        hov = tr["controller.mode"] == 2
        fig, ax = plt.subplots(figsize=(8, 3.6))
        ax.plot(tr.t[hov], (tr["plant.z"][hov] - 1e-3) * 1e6, lw=1)
        ax.set(xlabel="t [s]", ylabel="z - z_ce [um]", title="Fig 7: hover at z_ce = 1 mm")
        save(fig, "fig7_hover.png")
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6),
                                     gridspec_kw={"width_ratios": [2, 1]})
        a1.plot(tr.t, tr["plant.vz"] * 1e3, lw=1)
        a1.set(xlabel="t [s]", ylabel="v_z [mm/s]", title="Fig 8: mover speed")
        land = np.flatnonzero(tr["controller.mode"] == 3)
        if len(land):
            t_run = run_time(1e-3, PAPER.tau, PAPER.g)
            sel = (tr.t > tr.t[land[-1]] - 0.004) & (tr.t < tr.t[land[-1]] + 0.003)
            a2.plot(tr.t[sel], tr["plant.vz"][sel] * 1e3, lw=1)
            a2.set(xlabel="t [s]", ylabel="v_z [mm/s]",
                   title=f"landing (window end, t_run = {t_run:.4f} s)")
        save(fig, "fig8_speed.png")
    if "rise_error" in traces:
        t, err = traces["rise_error"]
        fig, ax = plt.subplots(figsize=(8, 3.2))
        ax.plot(t, err * 1e9, lw=1)
        ax.set(xlabel="t [s]", ylabel="z_sim - z_Eq9 [nm]",
               title="Error-free rise against the high-accuracy solution of Eq 9")
        save(fig, "rise_error.png")
    if "seeds" in traces:
        res = traces["seeds"]
        keys = [("switch_dz", 1e6, "switch height - z_ce [um]"),
                ("ripple_high", 1e6, "hover ripple high [um]"),
                ("ripple_low", 1e6, "hover ripple low [um]"),
                ("frequency", 1, "hover frequency [Hz]"),
                ("fall_height", 1e6, "last free fall [um]"),
                ("touchdown_speed", 1e3, "touchdown speed [mm/s]")]
        fig, axs = plt.subplots(2, 3, figsize=(10, 5))
        for ax, (k, s, label) in zip(axs.ravel(), keys, strict=True):
            ax.hist([r[k] * s for r in res], bins=12)
            ax.set_title(label, fontsize=9)
        fig.suptitle(f"Noisy paper run over {len(res)} seeds")
        save(fig, "seeds.png")
    observer_cases.figures(traces, outdir, save, plt)
    return files


BEGIN, END = "<!-- validation:begin -->", "<!-- validation:end -->"


def update_readme(readme: Path, rows: list[Row], report_dir: Path, n_seeds: int) -> None:
    """Replace the block between the validation markers of `readme` with the table and the
    main figures (paths relative to the readme)."""
    rows = [r for r in rows if not observer_cases.owns(r)]   # it has its own page
    text = readme.read_text()
    if BEGIN not in text or END not in text:
        raise ValueError(f"{readme}: no {BEGIN} ... {END} block to update")
    rel = Path(os.path.relpath(report_dir, readme.parent))
    ok = sum(r.passed for r in rows)
    figs = ["fig3_naive.png", "fig4_power.png", "fig6_height.png", "fig7_hover.png",
            "fig8_speed.png", "seeds.png"]
    block = [BEGIN, f"{ok}/{len(rows)} checks pass ({n_seeds} seeds for the noisy case; "
             "regenerate with `cosim validate --report docs/validation --seeds "
             f"{n_seeds} --update-readme README.md`).", "", markdown_table(rows), ""]
    block += [f"![{f}]({(rel / f).as_posix()})" for f in figs if (report_dir / f).exists()]
    block.append(END)
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    readme.write_text(head + "\n".join(block) + tail)


def write(rows: list[Row], traces: dict, outdir: Path, n_seeds: int,
          fmu_dir: str = "fmus") -> list[str]:
    """README.md for the paper's cases and observer.md for the observer case set (each only
    when its cases ran: a run of one set leaves the other's page as it was)."""
    outdir.mkdir(parents=True, exist_ok=True)
    files = figures(traces, outdir)
    obs_rows = [r for r in rows if observer_cases.owns(r)]
    rows = [r for r in rows if not observer_cases.owns(r)]
    obs_files = [f for f in files if f in observer_cases.FIGURES]
    files = [f for f in files if f not in obs_files]
    written = files + obs_files
    if obs_rows:
        (outdir / observer_cases.PAGE).write_text(
            observer_cases.markdown(obs_rows, obs_files, outdir, n_seeds, fmu_dir))
        written.append(observer_cases.PAGE)
        for key, name in observer_cases.RUN_FILES.items():
            if key in traces:       # each case set's runs in its own file
                (outdir / name).write_text(
                    json.dumps(observer_cases.runs_json(traces, key), indent=1))
                written.append(name)
    if rows:
        ok = all(r.passed for r in rows)
        md = ["# Validation against Lu & Ruan 2017", "",
              f"Generated by `cosim validate --report {outdir} --seeds {n_seeds}`: every case "
              "runs through the built FMUs and the master. "
              f"Result: **{'all pass' if ok else 'FAILURES'}** ({sum(r.passed for r in rows)}"
              f"/{len(rows)}).", "", markdown_table(rows), ""]
        md += [f"![{f}]({f})" for f in files]
        if obs_rows or (outdir / observer_cases.PAGE).exists():
            md += ["", observer_cases.LINK]
        (outdir / "README.md").write_text("\n".join(md) + "\n")
        written.append("README.md")
    if "seeds" in traces:
        (outdir / "seeds.json").write_text(json.dumps(traces["seeds"], indent=1, default=list))
    return written
