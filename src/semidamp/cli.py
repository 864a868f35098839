"""Command-line interface: ``semidamp scenarios | simulate | reproduce``.

Thin by design: it parses, loads a scenario, calls the library and prints. Bad input
(an unknown key, a NaN, a negative mass, ...) prints one line naming the key and the
value, exits with status 2 and writes nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Sequence

from .jsonutil import jsonable

__all__ = ["main"]

EXIT_OK, EXIT_FAILED_RUN, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """Bad command-line input (exit status 2)."""


def _load(args) -> Any:
    from .scenarios import load_scenario
    return load_scenario(args.scenario, overrides=args.set or [])


def _check_writable(path: str | None, what: str) -> None:
    if path is None:
        return
    parent = Path(path).expanduser().resolve().parent
    if not parent.is_dir():
        raise UsageError(f"{what}={path!r}: directory {str(parent)!r} does not exist")


def cmd_scenarios(args) -> int:
    from .scenarios import list_scenarios
    rows = list_scenarios()
    width = max(len(n) for n, _ in rows)
    for name, desc in rows:
        print(f"{name:<{width}}  {desc}")
    return EXIT_OK


def write_log(result, path: str) -> None:
    """Write ``t,x,xdot,force,command,mode,in_contact`` (SI units) to a CSV file."""
    import numpy as np
    cols = result.to_columns()
    data = np.column_stack([np.asarray(v, dtype=float) for v in cols.values()])
    np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="",
               fmt=["%.17g"] * 5 + ["%d", "%d"])


def cmd_simulate(args) -> int:
    scenario = _load(args)
    _check_writable(args.plot, "--plot")
    _check_writable(args.log, "--log")
    from .analysis import contact_metrics
    from .sim import simulate
    result = simulate(scenario)
    metrics = contact_metrics(result)
    payload = {"scenario": scenario.name, "success": result.success, "message": result.message, **metrics}
    if args.log:
        write_log(result, args.log)
    if args.plot:
        from .report.figures import plot_run
        plot_run(result, args.plot, title=scenario.name)
    if args.json:
        print(json.dumps(jsonable(payload)))
    else:
        print(f"{scenario.name}: {'ok' if result.success else 'FAILED'} ({result.message})")
        for k, v in metrics.items():
            print(f"  {k:<22} {'—' if v is None else (f'{v:.6g}' if isinstance(v, float) else v)}")
    return EXIT_OK if result.success else EXIT_FAILED_RUN


def cmd_reproduce(args) -> int:
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out={args.out!r}: exists and is not a directory")
    from .report.reproduce import reproduce
    summary = reproduce(out, progress=not args.quiet)
    print(f"wrote {out / 'report.md'} and {out / 'metrics.json'}")
    counts: dict[str, int] = {}
    for c in summary["claims"]:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    print("claims: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="semidamp", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=cmd_scenarios)

    s = sub.add_parser("simulate", help="simulate one scenario and print its contact metrics")
    s.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a configuration key (repeatable), e.g. controller.kp2=50")
    s.add_argument("--json", action="store_true", help="print exactly one JSON object")
    s.add_argument("--plot", metavar="FILE.png", help="save position/force/damping plots")
    s.add_argument("--log", metavar="FILE.csv", help="write t,x,xdot,force,command,mode,in_contact")
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("reproduce", help="reproduce the paper's figures and verdicts into a report")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_reproduce)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``semidamp`` console script; returns the exit status."""
    from .params import ParameterError
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ParameterError, UsageError) as exc:
        print(f"semidamp: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
