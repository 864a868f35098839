"""``semidamp bench-control``: run the control benchmark suite and write its report.

Exit codes: 0 when the suite ran (whatever the verdicts), 2 for bad arguments.
"""

from __future__ import annotations

import json
import math
import os

__all__ = ["add_parser", "cmd_bench_control"]


def add_parser(sub) -> None:
    """Register ``bench-control`` on the CLI's subparsers."""
    s = sub.add_parser("bench-control", help="benchmark every controller, tuned alike, on the same cases",
                       description="Tune every controller (paper, baselines) per loop class, run the case grid, "
                                   "judge the goal line, write report.md, results and figures.")
    s.add_argument("--out", default="bench", metavar="DIR", help="output directory (default bench/)")
    s.add_argument("--quick", action="store_true", help="the reduced grid (under two minutes)")
    s.add_argument("--budget", type=int, metavar="N", help="distinct tuning candidates per controller and loop "
                                                           "class, the same for all (default 24, 4 with --quick)")
    s.add_argument("--seed", type=int, default=0, help="seed of the split, the offsets, sensors and tuner")
    s.add_argument("--workers", type=int, metavar="N", help="processes (default: the machine's cores, at most 2)")
    s.add_argument("--loops", metavar="A,B", help="a subset of the loop classes")
    s.add_argument("--axis", action="append", default=[], metavar="NAME=V,V",
                   help="replace one axis of the grid (stiffness, damping, speed, surface), e.g. "
                        "stiffness=1e2,1e3; repeatable")
    s.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    s.add_argument("--quiet", action="store_true", help="no progress lines")
    s.set_defaults(func=cmd_bench_control)


def cmd_bench_control(args) -> int:
    """Run the suite (see :func:`semidamp.bench.run.run_suite`)."""
    from pathlib import Path

    from ..cli import UsageError
    from .cases import GRID, LOOP_CLASSES, QUICK_GRID
    from .goal import REFERENCE_BF
    from .report import summary, write_all
    from .run import run_suite
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out={args.out!r}: exists and is not a directory")
    budget = args.budget if args.budget is not None else (4 if args.quick else 24)
    if budget < 1:
        raise UsageError(f"--budget={budget!r}: must be >= 1")
    workers = args.workers if args.workers is not None else max(1, min(2, os.cpu_count() or 1))
    if workers < 1:
        raise UsageError(f"--workers={workers!r}: must be >= 1")
    loops = None
    if args.loops:
        loops = [v.strip() for v in args.loops.split(",") if v.strip()]
        bad = [v for v in loops if v not in LOOP_CLASSES]
        if bad or not loops:
            raise UsageError(f"--loops={args.loops!r}: must be among {', '.join(LOOP_CLASSES)}")
    grid = dict(QUICK_GRID if args.quick else GRID)
    for text in args.axis:
        name, _, values = text.partition("=")
        vals = [v.strip() for v in values.split(",") if v.strip()]
        if name not in grid or not vals:
            raise UsageError(f"--axis={text!r}: must be NAME=V,V with NAME among {', '.join(grid)}")
        if name == "surface":
            if set(vals) - {"known", "unknown"}:
                raise UsageError(f"--axis={text!r}: surface values must be known or unknown")
            grid[name] = tuple(vals)
        else:
            try:
                grid[name] = tuple(float(v) for v in vals)
            except ValueError:
                raise UsageError(f"--axis={text!r}: values must be numbers") from None
            if not all(math.isfinite(v) and (v >= 0 if name == "damping" else v > 0) for v in grid[name]):
                raise UsageError(f"--axis={text!r}: values must be finite and > 0 (damping: >= 0)")
    ref = REFERENCE_BF[::2] if args.quick else REFERENCE_BF
    result = run_suite(grid, budget=budget, seed=args.seed, workers=workers,
                       loops=loops, reference_bf=ref, progress=not (args.quiet or args.json))
    paths = write_all(result, out)
    if args.json:
        print(json.dumps(summary(result), default=str))
    else:
        print(f"wrote {paths['report']}, {paths['results']} and {len(paths['figures'])} figure(s)")
        for loop, d in summary(result)["loops"].items():
            print(f"  {loop}: " + ", ".join(f"{n} won {v['won']}/{v['cases']} (goal {v['goal_met']})"
                                            for n, v in d.items() if n != "tie") + f"; ties {d['tie']['cases']}")
    return 0
