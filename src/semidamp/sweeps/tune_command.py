"""``semidamp tune``: the command line of :func:`semidamp.tune`, its TOML output and figure.

Exit codes: 0 when the tuned scenario was written and is feasible (every constraint met on
the validation sample and the certificate holds), 1 when the best candidate found is not
(the file is still written, and its comment block says so), 2 for bad input (an unknown
key, a malformed or empty range, an empty box, ``--samples 0``, ``--budget 0``, a bad
``--max-peak``, an output path that cannot be written), with one line naming the problem
and no file.
"""

from __future__ import annotations

import json
import math
import sys

__all__ = ["add_parser", "cmd_tune", "scenario_toml", "plot_tune"]


def add_parser(sub) -> None:
    """Register ``tune`` on the CLI's subparsers."""
    s = sub.add_parser("tune", help="tune gains for the worst case over an uncertainty box, with a certificate",
                       description="Minimise the worst case over the uncertainty box (--uncertain) of an "
                                   "objective by choosing the free keys (--free), subject to zero contact "
                                   "losses, a peak-force bound and the stability certificate; write the tuned "
                                   "scenario as TOML.")
    s.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    s.add_argument("--uncertain", action="append", metavar="KEY=LO:HI",
                   help="an uncertain key: lo:hi or log:lo:hi (repeatable)")
    s.add_argument("--free", action="append", metavar="KEY=LO:HI",
                   help="a key to tune: lo:hi or log:lo:hi (repeatable)")
    s.add_argument("--objective", default="settling", choices=("settling", "peak", "rms"),
                   help="worst settling time, peak force or RMS force error (default settling)")
    s.add_argument("--max-peak", metavar="EXPR", help="peak-force bound: N, or <factor>*force_desired")
    s.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the search and the samples")
    s.add_argument("--budget", type=int, default=60, metavar="N", help="candidates scored (default 60)")
    s.add_argument("--samples", type=int, default=16, metavar="N",
                   help="random points of the box per candidate, plus its corners (default 16)")
    s.add_argument("--validate", type=int, default=64, metavar="N",
                   help="random points of the fresh validation sample, plus the corners (default 64)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="fix a configuration key (repeatable)")
    s.add_argument("--out", metavar="FILE.toml", help="write the tuned scenario")
    s.add_argument("--plot", metavar="FILE.png", help="the objective over the box: tuned gains against the own")
    s.add_argument("--backend", choices=("batch", "scalar"), default="batch",
                   help="batch: the compiled kernel where it applies (default); scalar: the reference path")
    s.add_argument("--json", action="store_true", help="print exactly one JSON object")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_tune)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return ("inf" if v > 0 else "-inf") if math.isinf(v) else ("nan" if math.isnan(v) else repr(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return json.dumps(str(v), ensure_ascii=False)


def _g(v) -> str:
    return "—" if v is None else f"{v:.6g}"


def _box(ranges) -> str:
    return "; ".join(f"{r.key} in [{r.lo:g}, {r.hi:g}]{' (log)' if r.log else ''}" for r in ranges)


def _figures(w: dict, unit: str) -> str:
    return (f"worst {_g(w['worst_finite'])} {unit} over the runs that have it, worst peak {_g(w['worst_peak_N'])} N, "
            f"{w['contact_losses']} contact losses, {w['failed']} runs failed or without the figure, "
            f"converged {w['converged']}/{w['points']}")


def _cert(c) -> str:
    rho = "" if c.spectral_radius is None else f", largest spectral radius {c.spectral_radius:.6g}"
    where = ", ".join(f"{k} = {v:.6g}" for k, v in c.worst_point.items())
    return (f"{'HOLDS' if c.holds else 'FAILS'} on {c.points} grid points ({c.unstable} unstable), "
            f"worst margin {c.worst_margin:.6g}{rho} at {where}")


def comment_lines(result) -> list[str]:
    """The comment block of the tuned TOML: the box, the objective, the certificate, the figures."""
    from .tune import OBJECTIVES
    from .tune_cert import STATEMENT
    unit = "s" if result.objective == "settling" else "N"
    bound = "no peak bound" if result.max_peak is None else f"peak force <= {result.max_peak:g} N"
    lines = [
        f"semidamp tune: {result.scenario.name}",
        f"objective: minimise the worst {OBJECTIVES[result.objective]} [{unit}] over the uncertainty box, subject "
        f"to every run succeeding with the figure, zero contact losses, {bound}, and the stability certificate",
        f"uncertainty box: {_box(result.uncertain)}",
        f"free box: {_box(result.free)}",
        "tuned: " + ", ".join(f"{k} = {v:.6g} (own {result.baseline_gains[k]:.6g})" for k, v in result.gains.items()),
        f"feasible: {'yes' if result.feasible else 'NO (the best candidate found misses a constraint)'}",
        f"search: seed {result.seed}, {result.evaluations} candidates, {result.samples['search']} points each "
        "(random + corners); " + _figures(result.search, unit),
        f"validation, fresh sample of {result.samples['validation']} points (random + corners): tuned gains: "
        + _figures(result.validation, unit),
        "validation, own gains on the same sample: " + _figures(result.baseline, unit),
        "certificate (tuned): " + _cert(result.certificate),
        "certificate (own gains): " + _cert(result.baseline_certificate),
        f"certificate means: {STATEMENT}",
        f"simulated verdict (tuned): {result.validation['converged']}/{result.validation['points']} validation runs "
        "converged (succeeded, settled or had the figure, no contact loss)",
    ]
    return lines


def scenario_toml(result) -> str:
    """The tuned scenario as TOML text (loadable by ``semidamp simulate``), with the comment block.

    Parameters
    ----------
    result : TuneResult

    Returns
    -------
    str
    """
    import textwrap
    out = []
    for line in comment_lines(result):
        out += ["# " + w for w in textwrap.wrap(line, 100, subsequent_indent="    ")]
    d = result.scenario.to_dict()
    out += ["", "[scenario]", f"name = {_value(d.pop('name'))}", f"description = {_value(d.pop('description'))}"]
    if result.scenario.notes:
        out.append(f"notes = {_value(result.scenario.notes)}")
    for section, table in d.items():
        out += ["", f"[{section}]"]
        out += [f"{k} = {_value(v)}" for k, v in table.items() if v is not None]
    return "\n".join(out) + "\n"


def plot_tune(result, path) -> None:
    """Save a figure of the objective over the validation sample: own gains and tuned gains.

    One uncertain key: the objective against it; two or more: a scatter over the first
    two, coloured by the objective on one scale. Runs without the figure (failed, no
    contact, never settled) are grey crosses.

    Parameters
    ----------
    result : TuneResult
    path : str or Path
        Figure file (format by extension).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from .tune import OBJECTIVES
    pts, unc = result.points, result.uncertain
    label = OBJECTIVES[result.objective]
    both = np.concatenate([result.values, result.baseline_values])
    finite = both[np.isfinite(both)]
    lo, hi = (finite.min(), finite.max()) if len(finite) else (0.0, 1.0)
    panels = (("own gains", result.baseline_values, result.baseline_certificate),
              ("tuned gains", result.values, result.certificate))
    if len(unc) == 1:
        fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
        order = np.argsort(pts[:, 0])
        for name, vals, cert in panels:
            ax.plot(pts[order, 0], vals[order], "o-", ms=3, label=f"{name} (certificate {'holds' if cert.holds else 'fails'})")
            bad = ~np.isfinite(vals)
            ax.plot(pts[bad, 0], np.full(bad.sum(), hi), "x", color="grey")
        ax.set_xlabel(unc[0].key)
        ax.set_ylabel(label)
        if unc[0].log:
            ax.set_xscale("log")
        ax.legend()
    else:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), sharex=True, sharey=True,
                                 constrained_layout=True)   # room for the titles and the colour bar
        for ax, (name, vals, cert) in zip(axes, panels):
            ok = np.isfinite(vals)
            sc = ax.scatter(pts[ok, 0], pts[ok, 1], c=vals[ok], vmin=lo, vmax=hi, cmap="viridis", s=25)
            ax.scatter(pts[~ok, 0], pts[~ok, 1], marker="x", color="grey", s=25)
            ax.set_title(f"{name}: worst {np.nanmax(vals) if ok.any() else float('nan'):.4g}\n"   # two lines, so
                         f"{int((~ok).sum())} without figure (×); certificate "                      # the two titles
                         f"{'holds' if cert.holds else 'fails'}", fontsize=9)                          # do not meet
            ax.set_xlabel(unc[0].key)
            if unc[0].log:
                ax.set_xscale("log")
            if unc[1].log:
                ax.set_yscale("log")
        axes[0].set_ylabel(unc[1].key)
        fig.colorbar(sc, ax=axes, label=label)
    fig.suptitle(f"{result.scenario.name}: {label} over the uncertainty box", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cmd_tune(args) -> int:
    """``semidamp tune``: see the module docstring."""
    from ..cli import UsageError, _check_writable
    from ..jsonutil import jsonable
    from ..outputs import atomic_file
    from ..params import ParameterError
    from .space import parse_range
    from .tune import tune
    if args.out is not None and not args.out.lower().endswith(".toml"):
        raise UsageError(f"--out={args.out!r}: the file must end in .toml")
    _check_writable(args.out, "--out")
    _check_writable(args.plot, "--plot", plot=True)
    if not args.uncertain:
        raise ParameterError("--uncertain", None, "empty box: give at least one --uncertain key=lo:hi")
    if not args.free:
        raise ParameterError("--free", None, "empty box: give at least one --free key=lo:hi")
    unc = [parse_range(u) for u in args.uncertain]
    free = [parse_range(f) for f in args.free]
    result = tune(args.scenario, uncertain=unc, free=free, objective=args.objective, max_peak=args.max_peak,
                  seed=args.seed, budget=args.budget, samples=args.samples, validate=args.validate,
                  overrides=args.set or [], backend=args.backend,
                  progress=not args.quiet and not args.json and sys.stderr.isatty())
    if args.out:
        text = scenario_toml(result)
        with atomic_file(args.out) as tmp:
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(text)
    if args.plot:
        with atomic_file(args.plot) as tmp:
            plot_tune(result, tmp)
    if args.json:
        print(json.dumps(jsonable(result.summary())))
    else:
        for line in comment_lines(result):
            print(line)
        if args.out:
            print(f"wrote {args.out}")
    return 0 if result.feasible else 1
