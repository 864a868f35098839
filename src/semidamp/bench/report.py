"""The suite's outputs: ``report.md``, ``results.parquet`` (``.csv`` without pandas/pyarrow),
``cases.csv`` (one row per case), the winner heat maps, and the JSON summary of ``--json``."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np


__all__ = ["summary", "write_results", "write_cases", "write_figures", "write_report", "write_all", "COLUMNS"]

#: Columns of the results table, in order.
COLUMNS = ("contestant", "case", "loop", "stiffness", "damping", "speed", "surface", "offset_m", "split",
           "success", "message", "stable", "first_contact_s", "impact_velocity_mps", "peak_force_N", "floor_N",
           "peak_over_floor", "peak_bound_N", "contact_losses", "settling_time_s", "settled_at_s", "energy_J",
           "rms_force_error_N", "final_force_N", "reference_settling_s", "goal", "winner", "params")


def _fmt(v, digits=3):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "—" if not math.isfinite(v) else f"{v:.{digits}g}"
    return str(v)


def _median(vals):
    vals = [v for v in vals if v is not None and math.isfinite(v)]
    return float(np.median(vals)) if vals else None


def summary(result) -> dict:
    """The ``--json`` summary: per loop class and contestant, the evaluation cases won and
    the goal-line verdicts; the cases no controller meets; the settings."""
    loops: dict = {}
    names = result.settings["contestants"]
    ev = [r for r in result.rows if r["split"] == "evaluation"]
    for loop in dict.fromkeys(r["loop"] for r in result.rows):
        mine = [r for r in ev if r["loop"] == loop]
        loops[loop] = {n: {"cases": sum(r["contestant"] == n for r in mine),
                           "won": sum(r["contestant"] == n and r["winner"] for r in mine),
                           "goal_met": sum(r["contestant"] == n and r["goal"] for r in mine)} for n in names}
        loops[loop]["tie"] = {"cases": len({r["case"] for r in mine if result.winners[r["case"]].startswith("tie")})}
    met: dict[str, list] = {}
    for r in result.rows:
        met.setdefault(r["case"], [])
        if r["goal"]:
            met[r["case"]].append(r["contestant"])
    split = {r["case"]: r["split"] for r in result.rows}
    return {"loops": loops,
            "goal_line": {case: sorted(v) for case, v in met.items()},
            "no_controller_meets": sorted(c for c, v in met.items() if not v and split[c] == "evaluation"),
            "no_reference": sorted(c for c, v in result.references.items() if v is None),
            "tuned": {f"{n}@{loop}": {"params": d.params, "cost": d.cost, "candidates": len(d.history),
                                      "budget": d.budget} for (n, loop), d in result.tuned.items()},
            "settings": result.settings}


def write_results(rows, path_stem: Path) -> Path:
    """Write rows to ``<stem>.parquet`` (pandas + pyarrow) or else ``<stem>.csv``; returns the path."""
    try:
        import pandas as pd
        import pyarrow  # noqa: F401
    except ImportError:
        path = path_stem.with_suffix(".csv")
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
        return path
    path = path_stem.with_suffix(".parquet")
    pd.DataFrame([{k: r.get(k) for k in COLUMNS} for r in rows]).to_parquet(path)
    return path


def write_figures(result, out: Path) -> list[Path]:
    """One heat map per loop class: the winner per (k_e, b_e), a panel per (v_c, surface);
    tuning cases are marked with a dot."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    names = result.settings["contestants"]
    grid = result.settings["grid"]
    ks, bs, vs = grid["stiffness"], grid["damping"], grid["speed"]
    colors = ["#1b9e77", "#66a61e", "#d95f02", "#7570b3", "#e7298a", "#e6ab02", "#a6761d"][:len(names)] + ["#bbbbbb"]
    labels = list(names) + ["tie"]
    cmap = ListedColormap(colors)
    paths = []
    by = {(r["loop"], r["stiffness"], r["damping"], r["speed"], r["surface"]): r for r in result.rows}
    for loop in dict.fromkeys(r["loop"] for r in result.rows):
        surfaces = [s for s in grid["surface"] if any((loop, k, b, v, s) in by for k in ks for b in bs for v in vs)]
        fig, axes = plt.subplots(len(vs), len(surfaces), figsize=(3.2 * len(surfaces) + 1.6, 2.6 * len(vs)),
                                 squeeze=False)
        for i, v in enumerate(vs):
            for j, s in enumerate(surfaces):
                ax = axes[i][j]
                img = np.full((len(bs), len(ks)), np.nan)
                for a, k in enumerate(ks):
                    for b_i, b in enumerate(bs):
                        r = by.get((loop, k, b, v, s))
                        if r is not None:
                            w = result.winners[r["case"]]
                            img[b_i, a] = len(names) if w.startswith("tie") else names.index(w)
                            if r["split"] == "tuning":
                                ax.plot(a, b_i, "k.", ms=4)
                ax.imshow(img, cmap=cmap, vmin=-0.5, vmax=len(names) + 0.5, origin="lower", aspect="auto")
                ax.set_xticks(range(len(ks)), [f"{k:.0e}" for k in ks], fontsize=7)
                ax.set_yticks(range(len(bs)), [f"{b:g}" for b in bs], fontsize=7)
                ax.set_title(f"v_c = {v:g} m/s, surface {s}", fontsize=8)
                if i == len(vs) - 1:
                    ax.set_xlabel("k_e [N/m]", fontsize=8)
                if j == 0:
                    ax.set_ylabel("b_e [N·s/m]", fontsize=8)
        handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colors]
        fig.legend(handles, labels, loc="center right", fontsize=7)
        fig.suptitle(f"winner per case, {loop} (dot: tuning case)", fontsize=9)
        fig.tight_layout(rect=(0, 0, 0.8, 0.95))
        p = out / f"winners-{loop}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def _loop_table(result, loop) -> list[str]:
    names = result.settings["contestants"]
    ev = [r for r in result.rows if r["loop"] == loop and r["split"] == "evaluation"]
    lines = ["| controller | cases | won | goal met | settled | median peak/floor | losses (total) | "
             "median settling [s] | median start→settled [s] | median energy [J] | median RMS error [N] | stable |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for n in names:
        rs = [r for r in ev if r["contestant"] == n]
        if not rs:
            continue
        lines.append("| " + " | ".join([
            n, str(len(rs)), str(sum(r["winner"] for r in rs)), str(sum(r["goal"] for r in rs)),
            str(sum(bool(r["success"]) and r["settling_time_s"] is not None for r in rs)),
            _fmt(_median([r["peak_over_floor"] for r in rs])),
            str(sum(r["contact_losses"] or 0 for r in rs)),
            _fmt(_median([r["settling_time_s"] for r in rs])), _fmt(_median([r["settled_at_s"] for r in rs])),
            _fmt(_median([r["energy_J"] for r in rs])), _fmt(_median([r["rms_force_error_N"] for r in rs])),
            str(sum(r["stable"] is True for r in rs))]) + " |")
    return lines


def _goal_table(result, loop) -> list[str]:
    rows = [r for r in result.rows if r["loop"] == loop]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    lines = ["| case (k_e / b_e / v_c / surface) | split | reference settling [s] | meets the goal | winner |",
             "|---|---|---|---|---|"]
    for c in cases:
        rs = [r for r in rows if r["case"] == c]
        met = [r["contestant"] for r in rs if r["goal"]]
        lines.append(f"| {c.split('/', 1)[1]} | {rs[0]['split']} | {_fmt(rs[0]['reference_settling_s'])} | "
                     f"{', '.join(met) if met else '**none**'} | {result.winners[c]} |")
    return lines


def _findings(result) -> list[str]:
    """Data-driven sentences: the paper's controller against fixed damping and the best baseline."""
    out = []
    ev = [r for r in result.rows if r["split"] == "evaluation"]
    for loop in dict.fromkeys(r["loop"] for r in result.rows):
        mine = [r for r in ev if r["loop"] == loop]
        by = {}
        for r in mine:
            by.setdefault(r["contestant"], []).append(r)
        goal = {n: sum(r["goal"] for r in rs) for n, rs in by.items()}
        won = {n: sum(r["winner"] for r in rs) for n, rs in by.items()}
        n_cases = len({r["case"] for r in mine})
        ties = len({r["case"] for r in mine if result.winners[r["case"]].startswith("tie")})
        best = max(won, key=lambda n: (won[n], goal[n]))
        sent = (f"**{loop}** ({n_cases} evaluation cases, {ties} of them tied: equal runs): most cases won by "
                f"{best} ({won[best]}); goal met by "
                + ", ".join(f"{n} {goal[n]}" for n in by) + ".")
        for a, b in (("paper", "fixed-damping"), ("paper-learning", "fixed-damping")):
            if a in by and b in by:
                pa = {r["case"]: r for r in by[a]}
                pb = {r["case"]: r for r in by[b]}
                lower = sum(1 for c in pa if pa[c]["peak_force_N"] is not None and pb[c]["peak_force_N"] is not None
                            and pa[c]["peak_force_N"] < pb[c]["peak_force_N"] * 0.999)
                faster = sum(1 for c in pa if pa[c]["settling_time_s"] is not None and
                             (pb[c]["settling_time_s"] is None or pa[c]["settling_time_s"] < pb[c]["settling_time_s"]))
                sent += f" {a} has the lower peak than {b} in {lower} and settles sooner in {faster} of {len(pa)}."
        out.append(sent)
    return out


def _order(r) -> tuple:
    from .goal import score
    return score(r)


def _beats(a, b) -> bool:
    return _order(a) < _order(b)


def _paragraph(result) -> list[str]:
    """Where semi-active damping helps, where it does not, and why: the comparisons in
    numbers (paper's controller against fixed damping, case by case, by the winner's
    ordering), with the mechanism each one points to."""
    ev = [r for r in result.rows if r["split"] == "evaluation"]
    names = result.settings["contestants"]
    if not {"paper", "fixed-damping"} <= set(names):
        return []
    cases: dict = {}
    for r in ev:
        cases.setdefault(r["case"], {})[r["contestant"]] = r
    per_loop, per_k, won_rows, lost_rows = {}, {}, [], []
    for c, d in cases.items():
        loop = d["paper"]["loop"]
        best = min((d[n] for n in ("paper", "paper-learning") if n in d), key=lambda r: _order(r))
        won = _beats(best, d["fixed-damping"])
        (won_rows if won else lost_rows).append((best, d["fixed-damping"]))
        a = per_loop.setdefault(loop, [0, 0])
        a[0], a[1] = a[0] + won, a[1] + 1
        b = per_k.setdefault(d["paper"]["stiffness"], [0, 0])
        b[0], b[1] = b[0] + won, b[1] + 1
    best_k = [k for k, (w, n) in sorted(per_k.items()) if n and w / n >= 0.5]
    worst_k = [k for k, (w, n) in sorted(per_k.items()) if n and w / n < 0.25]
    text = ("Against fixed damping tuned alike, the paper's semi-active controller (the better of: with the true "
            "k_e, learned) does better, by the winner's ordering, in " +
            ", ".join(f"{w}/{n} {loop} cases" for loop, (w, n) in per_loop.items()) + ". " +
            (f"It does so in at least half the cases at k_e = {', '.join(f'{k:g}' for k in best_k)} N/m"
             if best_k else "At no k_e does it do so in half the cases") +
            (f", and in under a quarter at k_e = {', '.join(f'{k:g}' for k in worst_k)} N/m. " if worst_k else ". "))

    def medians(pairs):
        return [_fmt(_median([p[i][k] for p in pairs])) for k in ("peak_over_floor", "settling_time_s")
                for i in (0, 1)]
    for label, pairs in (("Where it does better", won_rows), ("Where it does not", lost_rows)):
        if pairs:
            pw, pf, sw, sf = medians(pairs)
            goal = sum(bool(p[0]["goal"]) for p in pairs)
            text += (f"{label} ({len(pairs)} cases), its median peak/floor is {pw} against {pf} for fixed damping, "
                     f"its median settling {sw} s against {sf} s, and it meets the goal line in {goal}. ")
    text += ("The mechanism the law offers (eq. 9): b_v = λ|x − x_fd| is largest at the touch and vanishes at "
             "x_fd, so one set of gains can brake the impact and leave only b_f near x_fd, where one fixed b_f "
             "trades the peak against the settling time; it needs x_fd (k_e and the surface) and a loop fast "
             "enough to act during the impact. ")
    real = [d for d in cases.values() if d["paper"]["loop"] == "speed-100Hz-real" and d["paper"]["speed"] >= 0.3]
    if real:
        best = [min(r["peak_over_floor"] for r in d.values() if r["peak_over_floor"] is not None) for d in real
                if any(r["peak_over_floor"] is not None for r in d.values())]
        if best:
            text += (f"Where the actuator decides the peak it cannot help: in the 100 Hz -real class the robot "
                     f"(a = 0.25 m/s²) cannot brake from v_c >= 0.3 m/s within the 5 cm before the surface: in "
                     f"each such case even the lowest peak of any controller is {min(best):.3g}× the floor or more "
                     f"(up to {max(best):.3g}×). ")
    slow = [r for r in ev if r["contestant"] == "slow-approach"]
    if slow:
        won = sum(r["winner"] for r in slow)
        t_slow = _median([r["settled_at_s"] for r in slow])
        t_pap = _median([r["settled_at_s"] for r in ev if r["contestant"] == "paper"])
        text += (f"Nor can any contact law lower the jump b_e·v_c at the touch, which is the environment's: only a "
                 f"slower touch does, which is why the slow approach wins {won} of {len(slow)} evaluation cases "
                 f"and pays in the time from start to settled force (median {_fmt(t_slow)} s against "
                 f"{_fmt(t_pap)} s for the paper's controller). ")
    unk = [d for d in cases.values() if d["paper"]["surface"] == "unknown"]
    kn = [d for d in cases.values() if d["paper"]["surface"] == "known"]
    if unk and kn:
        g_u = sum(d["paper"]["goal"] or d.get("paper-learning", {}).get("goal", False) for d in unk)
        g_k = sum(d["paper"]["goal"] or d.get("paper-learning", {}).get("goal", False) for d in kn)
        text += (f"With the surface unknown, x_fd = x_s + F_d/k̂ rests on the detected and fitted surface: the "
                 f"paper's controller meets the goal in {g_u} of {len(unk)} unknown-surface cases and {g_k} of "
                 f"{len(kn)} known-surface cases.")
    return ["## Where semi-active damping helps, and where it does not", "", text, ""]


def write_report(result, out: Path, *, results_path: Path, figures) -> Path:
    """Write ``report.md`` (see the module); returns its path."""
    s = result.settings
    summ = summary(result)
    lines = ["# semidamp bench-control", "",
             f"{s['cases']} cases ({s['tuning_cases']} for tuning), {len(s['contestants'])} controllers, "
             f"{len(result.rows) + len(result.reference_rows) + s.get('tuning_runs', 0)} runs in "
             f"{s['wall_s']:.0f} s on {s['workers']} worker process(es) (tuning {s.get('wall_tuning_s', 0):.0f} s, "
             f"evaluation {s.get('wall_evaluation_s', 0):.0f} s, reference scan {s.get('wall_reference_s', 0):.0f} "
             f"s). Results: `{results_path.name}`; one row per case: `cases.csv`.", "",
             "## How", "",
             f"- **Grid:** k_e ∈ {s['grid']['stiffness']} N/m, b_e ∈ {s['grid']['damping']} N·s/m, v_c ∈ "
             f"{s['grid']['speed']} m/s, surface ∈ {s['grid']['surface']}; loop classes "
             f"{', '.join(dict.fromkeys(r['loop'] for r in result.rows))} (see `semidamp.bench.cases`). Every case "
             "starts 5 cm before the true surface at v_c and runs 1.5 s past the nominal touch; an unknown surface "
             "lies at a seeded offset in ±5 mm of the nominal one (`controller.surface = \"unknown\"`, detection "
             "by force: at the located crossings of the thresholds in the continuous class, over samples with a "
             "debounce in the others).",
             f"- **Tuning:** every controller, the paper's included, is tuned by the tuner of `semidamp tune`, "
             f"`{s['tuner']}` (a seeded Latin-hypercube start, then Nelder–Mead in the unit cube of the "
             f"controller's search box, `semidamp.bench.tuning.SPACES`), starting from the controller's own values, "
             f"with the same budget of {s['budget']} distinct candidates per controller and loop class, on the "
             f"tuning cases (a seeded {s['fraction']:.0%} of each loop class, seed {s['seed']}: "
             f"{s['tuning_cases']} of {s['cases']} cases, {s.get('tuning_runs', 0)} tuning runs). A candidate's "
             "score is the mean run cost over its loop class's tuning cases (not the worst case: some cases no "
             "controller can meet, and the worst case would tune for those alone; see `semidamp.bench.tuning`). "
             "Then every case is run with the tuned values; the tables count the evaluation cases only. Run cost "
             "(`semidamp.bench.tuning.run_cost`): settling time [s] (2.5 s + log1p(|F_end − F_d|/F_d) when it "
             "never settles) + 3·log1p(losses) + 3·log1p((peak/bound − 1)⁺); 102.5 for a failed run.",
             "- **Goal line:** 0 losses, peak ≤ max(1.1·F_d, 1.05·b_e·v_c), settling (from first contact) ≤ ½ "
             f"of the best fixed-damping reference run meeting the same peak bound (b_f scanned over "
             f"{[round(v, 3) for v in s['reference_bf']]} N·s/m with the tuned k_p2); where no reference run meets the "
             "bound the settling clause has no reference (cases listed below).",
             "- **Winner:** goal met first, then no failure, fewer losses, less peak excess, shorter settling, "
             "lower RMS force error (which decides where no run settles).", "",
             "## Tuned parameters", "",
             "| controller | loop class | parameters | mean tuning cost | candidates scored / budget |",
             "|---|---|---|---|---|"]
    for (n, loop), d in result.tuned.items():
        p = ", ".join(f"{k}={v:.4g}" for k, v in sorted(d.params.items())) or "(defaults)"
        lines.append(f"| {n} | {loop} | {p} | {d.cost:.3g} | {len(d.history)} / {d.budget} |")
    lines += ["", "## Findings", ""] + [f"- {t}" for t in _findings(result)] + [""] + _paragraph(result)
    for loop in dict.fromkeys(r["loop"] for r in result.rows):
        lines += [f"## {loop}", "", *_loop_table(result, loop), ""]
        fig = [p for p in figures if p.name == f"winners-{loop}.png"]
        if fig:
            lines += [f"![winners {loop}]({fig[0].name})", ""]
        lines += ["<details><summary>The goal line, per case</summary>", "", *_goal_table(result, loop), "",
                  "</details>", ""]
    none = summ["no_controller_meets"]
    lines += ["## Cases no controller meets (evaluation)", "",
              (", ".join(f"`{c}`" for c in none) if none else "none"), "",
              "## Cases without a fixed-damping reference", "",
              (", ".join(f"`{c}`" for c in summ["no_reference"]) if summ["no_reference"] else "none"), ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


def write_cases(result, path: Path) -> Path:
    """One row per case: its grid point, split, reference settling [s], winner and the
    controllers that meet the goal line (``;``-separated)."""
    met = summary(result)["goal_line"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "loop", "stiffness", "damping", "speed", "surface", "split", "reference_settling_s",
                    "winner", "goal_met_by"])
        for c in dict.fromkeys(r["case"] for r in result.rows):
            r = next(r for r in result.rows if r["case"] == c)
            ref = result.references.get(c)
            w.writerow([c, r["loop"], r["stiffness"], r["damping"], r["speed"], r["surface"], r["split"],
                        "" if ref is None else f"{ref:.6g}", result.winners[c], ";".join(met[c])])
    return path


def write_all(result, out: Path) -> dict:
    """Every output into ``out`` (created); returns their paths.

    Everything is written into a temporary directory inside ``out`` first and moved into
    place only when all of it was written, file by file (each an atomic rename): a failure
    leaves ``out`` as it was. Other files in ``out`` (e.g. a subdirectory of another run)
    are kept."""
    import os
    import tempfile
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".bench-control.", dir=out) as tmp:
        t = Path(tmp)
        res = write_results(result.rows, t / "results")
        ref = write_results(result.reference_rows, t / "reference")
        cases = write_cases(result, t / "cases.csv")
        figs = write_figures(result, t)
        rep = write_report(result, t, results_path=res, figures=figs)
        (t / "summary.json").write_text(json.dumps(summary(result), indent=1, default=str))
        for p in sorted(t.iterdir()):
            os.replace(p, out / p.name)
    return {"report": out / rep.name, "results": out / res.name, "reference": out / ref.name,
            "cases": out / cases.name, "figures": [out / f.name for f in figs]}
