"""Command-line interface: ``semidamp scenarios | simulate | estimate | stability | run | sweep | reproduce``.

Thin by design: it parses, loads a scenario, calls the library and prints. Bad input
(an unknown key, a NaN, a negative mass, ...) prints one line naming the key and the
value, exits with status 2 and writes nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Sequence

from .jsonutil import jsonable

__all__ = ["main"]

EXIT_OK, EXIT_FAILED_RUN, EXIT_USAGE, EXIT_INTERRUPT = 0, 1, 2, 130


class UsageError(Exception):
    """Bad command-line input (exit status 2)."""


def _load(args) -> Any:
    from .scenarios import load_scenario
    return load_scenario(args.scenario, overrides=args.set or [])


def _check_writable(path: str | None, what: str, *, plot: bool = False) -> None:
    """One line (exit 2) before any work when ``path`` cannot be written
    (:func:`semidamp.outputs.check_output`)."""
    from .outputs import OutputError, check_output
    try:
        check_output(path, what, plot=plot)
    except OutputError as exc:
        raise UsageError(str(exc)) from None


def cmd_scenarios(args) -> int:
    from .scenarios import list_scenarios
    rows = list_scenarios()
    width = max(len(n) for n, _ in rows)
    for name, desc in rows:
        print(f"{name:<{width}}  {desc}")
    return EXIT_OK


def write_log(result, path: str) -> None:
    """Write the run's log CSV: ``t,x,xdot,force,command,mode,in_contact`` (SI units), then
    ``k_hat,b_hat,x_fd`` when an estimator ran (see :meth:`semidamp.results.Log.to_csv`)."""
    from .outputs import atomic_file
    from .results import as_log
    with atomic_file(path) as tmp:
        as_log(result).to_csv(tmp)


def cmd_simulate(args) -> int:
    scenario = _load(args)
    _check_writable(args.plot, "--plot", plot=True)
    _check_writable(args.log, "--log")
    from .analysis import contact_metrics, estimator_metrics, stability
    from .sim import simulate
    st = stability(scenario)
    if not st["stable"]:
        worst = min(st["modes"], key=lambda m: m["margin"])
        if st["spectral_radius"] is not None:
            how = f"spectral radius {st['spectral_radius']:.4g}"
        else:
            how = f"max Re(eigenvalue) {worst['max_real_part']:.4g} 1/s"
        where = "free motion" if worst["b_v"] is None else f"contact at b_v = {worst['b_v']:g} N·s/m"
        print(f"semidamp: warning: {scenario.name} is predicted unstable ({how}, worst mode: {where}); "
              "see `semidamp stability`", file=sys.stderr)
    result = simulate(scenario)
    metrics = contact_metrics(result)
    est = estimator_metrics(result)
    payload = {"scenario": scenario.name, "success": result.success, "message": result.message, **metrics,
               "estimator": {k: est[k] for k in ("method", "k", "b", "converged_s")},
               "sensor_dropouts": result.extras.get("sensor_dropouts", {})}
    if args.log:
        write_log(result, args.log)
    if args.plot:
        from .outputs import atomic_file
        from .report.figures import plot_run
        with atomic_file(args.plot) as tmp:
            plot_run(result, tmp, title=scenario.name)
    if args.json:
        print(json.dumps(jsonable(payload)))
    else:
        print(f"{scenario.name}: {'ok' if result.success else 'FAILED'} ({result.message})")
        for k, v in list(metrics.items()) + [(f"estimator.{k}", v) for k, v in payload["estimator"].items()]:
            print(f"  {k:<22} {'—' if v is None else (f'{v:.6g}' if isinstance(v, float) else v)}")
    return EXIT_OK if result.success else EXIT_FAILED_RUN


def read_log(path: str):
    """Read a log CSV (see :func:`semidamp.results.read_csv`).

    Returns the :class:`~semidamp.results.Log` and the number of rows skipped
    (non-numeric, NaN or short). Raises :class:`UsageError` for a missing file or column.
    """
    from .results import read_csv
    try:
        return read_csv(path)
    except OSError as exc:
        raise UsageError(f"{path}: {exc.strerror}") from None
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def cmd_estimate(args) -> int:
    from .estimation import LEARNING_METHODS
    if args.method not in LEARNING_METHODS:
        raise UsageError(f"--method={args.method!r}: must be one of {', '.join(LEARNING_METHODS)}")
    _check_writable(args.plot, "--plot", plot=True)
    if args.contact_force is not None and not math.isfinite(args.contact_force):
        raise UsageError(f"--contact-force={args.contact_force!r}: must be a finite force [N]")
    log, skipped = read_log(args.log)
    from .estimation.offline import estimate_log
    result = estimate_log(log, args.method, contact_force=args.contact_force, all_rows=args.all_rows)
    hist, used = result.pop("history"), result["samples_used"]
    payload = {**result, "rows_skipped": skipped}
    for w in payload["warnings"]:
        print(f"semidamp: warning: {w}", file=sys.stderr)
    if args.plot and hist:
        from .outputs import atomic_file
        from .report.figures import plot_estimates
        with atomic_file(args.plot) as tmp:
            plot_estimates({args.method: hist}, tmp, title=f"{args.method} on {Path(args.log).name}")
    if args.json:
        print(json.dumps(jsonable(payload)))
    else:
        fit = payload["fit"]
        print(f"{args.method}: k = {payload['k']} N/m, b = {payload['b']} N·s/m "
              f"({used} contact samples, {payload['rows_rejected']} refused by the learner, {skipped} rows skipped); "
              f"whole-log fit k = {fit['k']} ± {fit['k_se']} N/m, b = {fit['b']} ± {fit['b_se']} N·s/m, "
              f"condition {fit['condition_number']}")
    return EXIT_OK


def cmd_stability(args) -> int:
    from .analysis import stability
    st = stability(_load(args))
    if args.json:
        print(json.dumps(jsonable(st)))
        return EXIT_OK
    rho = "" if st["spectral_radius"] is None else f", spectral radius {st['spectral_radius']:.6g}"
    print(f"{st['scenario']}: {'stable' if st['stable'] else 'UNSTABLE'} ({st['kind']}{rho})")
    for m in st["modes"]:
        where = "free motion" if m["b_v"] is None else f"contact, b_v = {m['b_v']:g}"
        key = "spectral_radius" if "spectral_radius" in m else "max_real_part"
        print(f"  {where:<28} {key} = {m[key]:.6g}  {'stable' if m['stable'] else 'UNSTABLE'}")
    print("paper conditions (SI units; they mix units and do not enter the verdict):")
    for c in st["paper_conditions"]:
        print(f"  {c['condition']:<24} at {c['at']:<9} {c['lhs']:.6g} vs {c['rhs']:.6g}: "
              f"{'holds' if c['holds'] else 'fails'}")
    return EXIT_OK


def cmd_reproduce(args) -> int:
    from .outputs import OutputError, check_output
    try:
        check_output(args.out, "--out", directory=True)
    except OutputError as exc:
        raise UsageError(str(exc)) from None
    out = Path(args.out)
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
    s.add_argument("--log", metavar="FILE.csv",
                   help="write t,x,xdot,force,command,mode,in_contact (and k_hat,b_hat,x_fd when learning)")
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("estimate", help="estimate k_e and b_e from a recorded log (t,x,xdot,force)")
    s.add_argument("log", metavar="LOG.csv", help="CSV with a header and columns t, x, xdot, force (SI)")
    s.add_argument("--method", default="ls", help="bfgs | bfgs-fresh | bfgs-cumulative | lbfgs | rls | ls")
    s.add_argument("--contact-force", type=float, metavar="N",
                   help="rows with force > N are contact (default: rows with x > 0)")
    s.add_argument("--all-rows", action="store_true",
                   help="fit every row (a bilateral spring bench, no contact gating)")
    s.add_argument("--json", action="store_true", help="print exactly one JSON object")
    s.add_argument("--plot", metavar="FILE.png", help="plot the estimates over the log's time")
    s.set_defaults(func=cmd_estimate)

    s = sub.add_parser("stability", help="stability of every linear mode (and the paper's conditions)")
    s.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a configuration key")
    s.add_argument("--json", action="store_true", help="print exactly one JSON object")
    s.set_defaults(func=cmd_stability)

    from .robot.command import add_parser as add_run
    add_run(sub)
    from .sweeps.command import add_parser as add_sweep
    add_sweep(sub)
    from .twin.command import add_parser as add_twin
    add_twin(sub)
    from .bench.command import add_parser as add_bench_control
    add_bench_control(sub)

    s = sub.add_parser("reproduce", help="reproduce the paper's figures and verdicts into a report")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_reproduce)
    return p


def _printable(text: str) -> str:
    """``text`` on one line: control and other unprintable characters (from the user's
    own input, echoed in a message) as escapes, e.g. ``\\x1e``."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``semidamp`` console script; returns the exit status."""
    from .params import ParameterError
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ParameterError, UsageError) as exc:
        print(f"semidamp: error: {_printable(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("semidamp: interrupted; nothing partial was written", file=sys.stderr)
        return EXIT_INTERRUPT
    except BrokenPipeError:            # e.g. `semidamp stability x | head` (before OSError: a subclass)
        sys.stderr.close()
        return EXIT_OK
    except OSError as exc:             # e.g. the disk filled up while writing (the write left nothing)
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"semidamp: error: {_printable(f'{where}{exc.strerror or exc}')}", file=sys.stderr)
        return EXIT_FAILED_RUN


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
