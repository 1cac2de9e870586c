"""`cosim validate [--report DIR] [--seeds N] [--fmus DIR] [--case NAME ...]`."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from . import cases, observer_cases, observer_stage, report, runs, tables

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--report", metavar="DIR", help="write a Markdown report and figures here")
    p.add_argument("--seeds", type=int, default=20, metavar="N",
                   help="seeds of the noisy paper run and of the observer case set "
                        "(default 20; at least 1)")
    p.add_argument("--fmus", metavar="DIR", default=str(runs.ROOT / "fmus"),
                   help="folder of the built FMUs (default: the project's fmus/)")
    p.add_argument("--case", action="append", metavar="NAME",
                   help=f"run only these cases ({', '.join(cases.CASES)}; default: all of "
                        f"them) or the case set {observer_cases.NAME} (ObserverController "
                        "against the issue 14 targets beside the paper strategy, 4 runs per "
                        "seed, best with --fmus fmus/native; not in the default run) or "
                        f"{observer_stage.NAME} (issue 25: the conditions of a real stage, "
                        f"{len(observer_stage.CONDITIONS)} of them, 2 runs each per seed); "
                        "repeatable")
    p.add_argument("--update-readme", metavar="FILE",
                   help="with --report: put the table and figures into FILE between "
                        "<!-- validation:begin --> and <!-- validation:end -->")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                   help="processes for the noisy seeds and the observer case set's runs "
                        "(default: 2 or the cores)")


def _bad(msg: str) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return EXIT_BAD_INPUT


def run(args: argparse.Namespace) -> int:
    names = args.case or list(cases.CASES)
    observer_sets = (observer_cases.NAME, observer_stage.NAME)
    known = [*cases.CASES, *observer_sets]
    unknown = [n for n in names if n not in known]
    if unknown:
        return _bad(f"--case: unknown case(s) {', '.join(unknown)}; the cases are "
                    f"{', '.join(known)}")
    if args.seeds < 1:
        return _bad(f"--seeds {args.seeds}: at least 1 seed")
    try:
        fmus = runs.fmu_paths(Path(args.fmus))
        if any(n in observer_sets for n in names):
            obs_fmus = observer_cases.fmu_paths(Path(args.fmus))
    except runs.MissingFMU as e:
        return _bad(str(e))
    outdir = Path(args.report) if args.report else None
    readme = Path(args.update_readme) if args.update_readme else None
    if readme is not None:
        if outdir is None:
            return _bad("--update-readme needs --report (the figures it links)")
        if report.BEGIN not in (readme.read_text() if readme.is_file() else ""):
            return _bad(f"--update-readme {readme}: no {report.BEGIN} block in that file")
        if all(n in observer_sets for n in names):
            return _bad(f"--update-readme: the {observer_cases.NAME} case set has its own "
                        f"page ({observer_cases.PAGE} in the report), not the README's table")
    if outdir is not None:
        try:   # fail before hours of work, not after
            outdir.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=outdir):
                pass
        except OSError as e:
            return _bad(f"--report {outdir}: cannot write there ({e.strerror or e})")
    rows, traces = [], {}
    for name in names:
        t0 = time.perf_counter()
        if name == "noisy":
            r, tr = cases.case_noisy(fmus, args.seeds, workers=args.workers)
        elif name == observer_cases.NAME:
            r, tr = observer_cases.case_observer(obs_fmus, args.seeds, workers=args.workers)
        elif name == observer_stage.NAME:
            r, tr = observer_stage.case_stage(   # resumable in the report's folder
                obs_fmus, args.seeds, workers=args.workers,
                store=outdir / observer_stage.STORE if outdir is not None else None)
        else:
            r, tr = cases.CASES[name](fmus)
        rows += r
        traces.update(tr)
        print(f"[{name}: {time.perf_counter() - t0:.1f} s]", file=sys.stderr)
    paper_rows = [r for r in rows if not observer_cases.owns(r)]
    obs_rows = [r for r in rows if observer_cases.owns(r)]
    print("\n\n".join(t for t in (paper_rows and tables.text_table(paper_rows),
                                   obs_rows and tables.text_table(obs_rows,
                                                                  observer_cases.HEAD)) if t))
    ok = all(r.passed for r in rows)
    print(f"\n{sum(r.passed for r in rows)}/{len(rows)} pass" + ("" if ok else ": FAILURES"))
    if outdir is not None:
        files = report.write(rows, traces, outdir, args.seeds, args.fmus)
        pages = [f for f in files if f.endswith(".md")]
        print(f"report -> {', '.join(str(outdir / f) for f in pages)} ({len(files)} files)")
        if readme is not None:
            report.update_readme(readme, rows, outdir, args.seeds)
            print(f"table -> {readme}")
    return EXIT_OK if ok else EXIT_FAILED


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="cosim validate", description=__doc__)
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
