"""``semidamp reproduce``: rerun the paper's simulations and write an honest report.

Writes ``report.md``, its PNG figures and ``metrics.json`` into a directory. Every
verdict is computed from the claim records (:mod:`semidamp.report.claims`). Where a
claim fails in the faithful simulation, one sweep per candidate explanation (control
period, environment damping b_e, unilateral contact) shows the setting that comes
closest to the claim. The scenarios themselves are never tuned toward the paper.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from .. import __version__
from ..analysis import compare_runs, contact_metrics, estimator_metrics
from ..analysis.stability import largest_stable_period, spectral_map, stability, stable_intervals, stable_ke_range
from ..estimation import LEARNING_METHODS
from ..jsonutil import jsonable
from ..scenarios import load_scenario
from ..sim import simulate
from .claims import Claim, load_claims, verdict
from .figures import (plot_cases, plot_comparison, plot_estimates, plot_learning, plot_paper_figure,
                      plot_stability_map, plot_sweep)

__all__ = ["reproduce", "CANDIDATES", "LAMBDA_SWEEP", "PAPER_FIGURES"]

#: Base scenarios and the paper figure each one reproduces.
PAPER_FIGURES = {"paper-fig4": ("Fig. 4", False), "paper-fig5": ("Fig. 5", False),
                 "paper-fig8": ("Fig. 8", True)}

#: Candidate explanations of a disagreement: (key, label, values).
CANDIDATES = (
    ("controller.period", "control period T [s] (0 = continuous)",
     (0.0, 1e-4, 2e-4, 3e-4, 5e-4, 7e-4, 8e-4, 9e-4, 1e-3)),
    ("environment.damping", "environment damping b_e [N·s/m]", (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)),
    ("environment.unilateral", "unilateral contact (surface cannot pull)", (False, True)),
)

#: The learning scenario of figs. 6–8.
LEARNING_SCENARIO = "paper-fig8-learning"

#: The UR10 cases of section 5.2 (each also as "<name>-real").
UR10_CASES = ("ur10-balloon-bf50", "ur10-balloon-bf500", "ur10-balloon-semiactive",
              "ur10-plate-bf1800", "ur10-plate-semiactive")
#: Environment stiffness values [N/m] swept per UR10 environment.
UR10_KE = {"balloon": (250.0, 500.0, 1000.0, 2000.0, 4000.0, 8000.0, 16000.0),
           "plate": (1e3, 3e3, 1e4, 3e4, 1e5, 3e5)}
#: One ingredient of the realistic variants at a time, added to the ideal case.
ABLATION = (("100 Hz force sensor, σ 0.1 N, 15 Hz filter; x, ẋ noise",
             {"sensor.force_period": 0.01, "sensor.force_noise": 0.1, "sensor.force_cutoff": 15.0,
              "sensor.position_noise": 1e-5, "sensor.velocity_noise": 1e-4, "sensor.seed": 1}),
            ("8 ms velocity lag", {"actuator.lag": 0.008}),
            ("1 period command delay", {"actuator.delay": 1}),
            ("accel limit 0.25 m/s² (speedL default)", {"actuator.accel_limit": 0.25}))

#: λ values [N·s/m²] of the fig. 8 sweep.
LAMBDA_SWEEP = (0.0, 1e4, 3e4, 1e5, 3e5, 8.99e5, 2e6, 5e6)

SWEEP_METRICS = ("peak_force_N", "post_impact_peak_N", "max_penetration_m", "settling_time_s",
                 "contact_losses", "energy_J", "rms_force_error_N")


class _Runner:
    """Runs scenarios once each (cached by name and overrides), with a progress bar."""

    def __init__(self, progress: bool) -> None:
        self.cache: dict[tuple, dict[str, Any]] = {}
        self.timing: dict[tuple, tuple[float, float]] = {}
        self.results: dict[tuple, Any] = {}
        self.bar = tqdm(total=0, desc="reproduce", unit="run", disable=not progress, leave=False)

    def plan(self, n: int) -> None:
        self.bar.total += n
        self.bar.refresh()

    def metrics(self, name: str, overrides: tuple = (), *, keep: bool = False,
                known: Any = None) -> dict[str, Any]:
        """Contact and estimator metrics of one run; ``known`` adds the comparison with
        a known-environment run; ``keep`` keeps the result for figures."""
        key = (name, overrides)
        if key not in self.cache:
            self.bar.set_postfix_str(f"{name} {' '.join(f'{k}={v}' for k, v in overrides)}"[:60])
            t0 = time.perf_counter()
            res = simulate(load_scenario(name, dict(overrides)))
            t1 = time.perf_counter()
            m = contact_metrics(res)
            for k, v in estimator_metrics(res).items():
                m[k if k.startswith("x_fd") else f"estimator_{k}"] = v
            if known is not None:
                # over a fixed 0.1 s after contact, so the verdict does not depend on sim.duration
                m["force_rms_vs_known_N"] = compare_runs(res, known, key="force", window=0.1)["rms"]
                m["position_rms_vs_known_m"] = compare_runs(res, known, key="x", window=0.1)["rms"]
            m["success"], m["message"] = res.success, res.message
            self.timing[key] = (t1 - t0, time.perf_counter() - t1)
            self.cache[key] = m
            if not overrides or keep:
                self.results[key] = res
            self.bar.update(1)
        return self.cache[key]

    def close(self) -> None:
        self.bar.close()


def _fmt(v: Any, digits: int = 5) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "—"
        return f"{v:.{digits}g}"
    return str(v)


def _claim_sweeps(claim: Claim, runner: _Runner) -> list[dict[str, Any]]:
    rows = []
    for key, label, values in CANDIDATES:
        pts = []
        for val in values:
            ov = ((key, val),)
            metrics = {s: runner.metrics(s, ov) for s in claim.scenarios()}
            v = verdict(claim, metrics)
            pts.append({"value": val, "measured": v["measured"], "target": v["target"],
                        "holds": v["verdict"] == "holds",
                        "distance": claim.distance(v["measured"], v["target"])})
        best = min(pts, key=lambda p: p["distance"])
        rows.append({"candidate": key, "label": label, "points": pts, "closest": best})
    return rows


def reproduce(out: Path | str, *, progress: bool = True) -> dict[str, Any]:
    """Run the reproduction and write ``report.md``, figures and ``metrics.json``.

    Parameters
    ----------
    out : path
        Output directory (created if missing).
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    dict
        The content of ``metrics.json``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    claims = load_claims()
    runner = _Runner(progress)
    try:
        runner.plan(len(PAPER_FIGURES) + len(LEARNING_METHODS))
        base = {name: runner.metrics(name) for name in PAPER_FIGURES}
        known = runner.results[("paper-fig8", ())]
        learn = {m: runner.metrics(LEARNING_SCENARIO, (("estimator.method", m),), keep=True, known=known)
                 for m in LEARNING_METHODS}
        core = [c for c in claims if not c.per_method]
        needed = sorted(({s for c in core for s in c.scenarios()}
                         | set(UR10_CASES) | {c + "-real" for c in UR10_CASES}) - set(base))
        runner.plan(len(needed))
        for name in needed:
            base[name] = runner.metrics(name)
        verdicts = [verdict(c, base) for c in core]
        # the candidate explanations concern the paper's simulations (figs. 4, 5, 8)
        failing = [c for c, v in zip(core, verdicts)
                   if v["verdict"] == "fails" and c.scenarios() <= set(PAPER_FIGURES)]
        learn_verdicts = [verdict(c, {c.scenario: learn[m]}, method=m)
                          for c in claims if c.per_method for m in LEARNING_METHODS]
        per_scenario_runs = {s for c in failing for s in c.scenarios()}
        runner.plan(len(per_scenario_runs) * sum(len(v) for _, _, v in CANDIDATES) + len(LAMBDA_SWEEP))
        sweeps = {c.id: _claim_sweeps(c, runner) for c in failing}
        lam = [runner.metrics("paper-fig8", (("controller.lam", v),)) for v in LAMBDA_SWEEP]
        runner.plan(sum(len(UR10_KE[c.split("-")[1]]) for c in UR10_CASES)
                    + len(UR10_CASES) * len(ABLATION))
        ke_sweep = {c: [runner.metrics(c, (("environment.stiffness", k),)) for k in UR10_KE[c.split("-")[1]]]
                    for c in UR10_CASES}
        ablation = {c: [runner.metrics(c, tuple(ov.items())) for _, ov in ABLATION] for c in UR10_CASES}
    finally:
        runner.close()

    # ---- figures ----
    figs: dict[str, str] = {}
    results = {name: runner.results[(name, ())] for name in PAPER_FIGURES}
    for name, (fig, damping) in PAPER_FIGURES.items():
        fn = f"{name}.png"
        sc = results[name].scenario
        plot_paper_figure(results[name], out / fn, damping=damping,
                          title=f"{fig} analogue ({name}): b_f = {sc.controller.bf:g}, λ = {sc.controller.lam:g}")
        figs[name] = fn
    plot_comparison({n: results[n] for n in PAPER_FIGURES}, out / "comparison.png",
                    title="Figs. 4, 5, 8 analogues at first contact")
    plot_sweep(LAMBDA_SWEEP, {m: [r[m] for r in lam] for m in SWEEP_METRICS}, out / "lambda_sweep.png",
               xlabel="λ [N·s/m²]", title="paper-fig8: λ sweep (b_f = 1)", logx=True)
    for key, label, values in CANDIDATES[:2]:
        series = {}
        for c in failing:
            for row in sweeps[c.id]:
                if row["candidate"] == key:
                    series[f"{c.id}: {c.metric}"] = [p["measured"] for p in row["points"]]
        if series:
            fn = f"sweep_{key.split('.')[-1]}.png"
            plot_sweep(list(values), series, out / fn, xlabel=label,
                       title=f"failing claims vs {label}",
                       target={f"{c.id}: {c.metric}": v["target"] for c, v in zip(claims, verdicts)
                               if c in failing and v["target"] is not None})
            figs[f"sweep:{key}"] = fn

    lres = {m: runner.results[(LEARNING_SCENARIO, (("estimator.method", m),))] for m in LEARNING_METHODS}
    t_fc = next(e.t for e in known.events if e.kind == "contact")
    win = (t_fc - 0.002, t_fc + 0.05)
    ke, be = known.scenario.environment.stiffness, known.scenario.environment.damping
    plot_estimates({m: np.column_stack([r.est_t, r.est_k, r.est_b]) for m, r in lres.items()},
                   out / "fig6_estimates.png", title="Fig. 6 analogue: k̂ and b̂ (paper-fig8-learning)",
                   truth=(ke, be), t_window=win)
    plot_learning({m: (r.est_t, r.est_x_fd) for m, r in lres.items()}, out / "fig7_x_fd.png",
                  title="Fig. 7 analogue: x_fd = F_d / max(k̂, k_min)", ylabel="x_fd [m]",
                  truth=known.force_desired / ke, t_window=win, logy=True)
    default = load_scenario(LEARNING_SCENARIO).estimator.method
    plot_comparison({"known environment (paper-fig8)": known, f"learned: {default}": lres[default],
                     "learned: bfgs (paper's Algorithm 1)": lres["bfgs"]}, out / "fig8_learning.png",
                    title="Fig. 8 analogue: known vs learned environment")
    # ---- UR10 figures (figs. 10, 11, 13, 14 analogues), ideal and realistic ----
    for suf, label in (("", "ideal sensor and actuator"), ("-real", "realistic sensor and actuator")):
        res = {c: runner.results[(c + suf, ())] for c in UR10_CASES}
        sc = {c: r.scenario.controller for c, r in res.items()}
        lab = {c: f"λ = {sc[c].lam:g}, b_f = {sc[c].bf:g}" for c in res}
        plot_cases({lab[c]: res[c] for c in UR10_CASES[:3]}, out / f"fig10_balloon{suf}.png",
                   title=f"Fig. 10 analogue: balloon, F_d = 10 N ({label})")
        plot_cases({lab[c]: res[c] for c in UR10_CASES[3:]}, out / f"fig13_plate{suf}.png",
                   title=f"Fig. 13 analogue: aluminium plate, F_d = 50 N ({label})")
        for c, fig, fn in (("ur10-balloon-semiactive", "Fig. 11", "fig11_balloon_learning"),
                           ("ur10-plate-semiactive", "Fig. 14", "fig14_plate_learning")):
            r = res[c]
            ke = r.scenario.environment.stiffness
            plot_learning({"k̂ [N/m]": (r.est_t, r.est_k)}, out / f"{fn}{suf}_k.png",
                          title=f"{fig} analogue: learned k_e ({c}{suf})", ylabel="k̂ [N/m]", truth=ke)
            plot_learning({"x_fd [m]": (r.est_t, r.est_x_fd)}, out / f"{fn}{suf}_xfd.png",
                          title=f"{fig} analogue: x_fd ({c}{suf})", ylabel="x_fd [m]",
                          truth=r.force_desired / ke, logy=True)
    # ---- stability (issue 5): maps, stable ranges, the paper's conditions ----
    periods, kes = np.logspace(-4, -1.5, 26), np.logspace(2, 6, 29)
    map_cases = {"section 5.1 gains (paper-fig8, b_v over [0, 899])": "paper-fig8",
                 "UR10 gains, balloon λ = 2e4, b_f = 50": "ur10-balloon-semiactive",
                 "UR10 gains, plate λ = 5e5, b_f = 400": "ur10-plate-semiactive"}
    plot_stability_map({lab: spectral_map(load_scenario(n), periods, kes) for lab, n in map_cases.items()},
                       periods, kes, out / "stability_map.png",
                       title="Spectral radius of the worst linear mode over (T, k_e)")
    stab = {
        "largest_stable_T": {n: largest_stable_period(load_scenario(n)) for n in PAPER_FIGURES},
        "ur10_stable_ke": {c: stable_ke_range(load_scenario(c)) for c in UR10_CASES},
        "verdicts": {n: {k: v for k, v in stability(load_scenario(n)).items() if k != "modes"}
                     for n in list(PAPER_FIGURES) + list(UR10_CASES)},
        "intervals": {},
    }
    grids = {"bf": np.r_[0.0, np.logspace(0, 4, 25)], "kp2": np.r_[0.0, np.logspace(-2, 3, 25)],
             "bv0": np.r_[0.0, np.logspace(0, 4, 25)]}
    for c in UR10_CASES:
        stab["intervals"][c] = {}
        for ke in UR10_KE[c.split("-")[1]][::2]:
            s_ke = load_scenario(c, {"environment.stiffness": ke})
            stab["intervals"][c][ke] = {k: stable_intervals(s_ke, k, g, refine=25) for k, g in grids.items()}
    summary = {
        "semidamp_version": __version__,
        "generated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "scenarios": base,
        "claims": verdicts + learn_verdicts,
        "learning": {"scenario": LEARNING_SCENARIO, "default_method": default, "methods": learn},
        "disagreements": sweeps,
        "lambda_sweep": [{"lam": v, **{k: r[k] for k in SWEEP_METRICS}, "success": r["success"]}
                         for v, r in zip(LAMBDA_SWEEP, lam)],
        "stability": stab,
        "ur10": {
            "cases": {c: {"ideal": base[c], "real": base[c + "-real"]} for c in UR10_CASES},
            "ke_sweep": {c: [{"k_e": k, "converges": _converges(m), **{x: m[x] for x in UR10_KEYS}}
                             for k, m in zip(UR10_KE[c.split("-")[1]], ke_sweep[c])] for c in UR10_CASES},
            "ablation": {c: [{"ingredient": lab, "converges": _converges(m), **{x: m[x] for x in UR10_KEYS}}
                             for (lab, _), m in zip(ABLATION, ablation[c])] for c in UR10_CASES},
        },
    }
    (out / "metrics.json").write_text(json.dumps(jsonable(summary), indent=2))
    (out / "report.md").write_text(_markdown(summary, figs, results))
    return summary


CMP = {"approx": "≈", "eq": "=", "le": "≤", "ge": "≥", "lt": "<", "gt": ">"}
UR10_KEYS = ("peak_force_N", "settling_time_s", "contact_losses", "final_force_N", "success")


def _converges(m: dict[str, Any]) -> bool:
    """A UR10 run converges when it completes and its force settles in the 2 % band."""
    return bool(m["success"] and m["settling_time_s"] is not None)


def _markdown(summary: dict[str, Any], figs: dict[str, str], results: dict[str, Any]) -> str:
    L: list[str] = []
    w = L.append
    w("# semidamp reproduction report")
    w("")
    w(f"Wang et al., *Virtual semi-active damping learning control for robot manipulators "
      f"interacting with unknown environment*, J. Vibration and Control (2020), section 5.1. "
      f"Generated by semidamp {summary['semidamp_version']} on {summary['generated']}.")
    w("")
    w("The simulations are faithful to the paper's equations: plant (1), bilateral "
      "Kelvin–Voigt contact (2) exactly as written, hybrid controller (3) switching on x, "
      "semi-active damping (9) with x_fd = F_d/k_e. Continuous-time control, as in the "
      "paper. Linear modes are solved exactly (matrix exponentials); the semi-active "
      "mode is integrated with DOP853 (rtol 1e-11); contact and release are located "
      "events; every metric is refined on the dense solution. Parameters: M = 1 kg, "
      "k_e = 1e4 N/m, b_e = 20 N·s/m, x0 = −1 m, x_d = t² − 1, F_d = 10 N, k_p1 = 5000, "
      "k_d = 100, k_p2 = 100. For fig. 8, λ was fixed in advance by the rule "
      "b_f + λ·x_fd = 900 (fig. 5's damping at first touch): λ = 8.99e5.")
    w("")
    w("## Metrics")
    w("")
    keys = ("first_contact_s", "impact_velocity_mps", "peak_force_N", "post_impact_peak_N",
            "max_penetration_m", "settling_time_s", "settled_at_s", "contact_losses", "airborne_s",
            "final_force_N", "rms_force_error_N", "energy_J")
    names = [n for n in summary["scenarios"] if n in PAPER_FIGURES]
    w("| metric | " + " | ".join(names) + " |")
    w("|---|" + "---|" * len(names))
    for k in keys:
        w(f"| `{k}` | " + " | ".join(_fmt(summary["scenarios"][n][k]) for n in names) + " |")
    w("")
    for name in names:
        if name not in PAPER_FIGURES:
            continue
        fig = PAPER_FIGURES[name][0]
        w(f"### {fig} analogue: `{name}`")
        w("")
        w(f"![{name}]({figs[name]})")
        w("")
    w("![comparison](comparison.png)")
    w("")
    w("## Claims")
    w("")
    w("Each verdict is computed from a claim record (`semidamp/report/claims.toml`): the "
      "paper's words, a metric, a comparator and a tolerance.")
    w("")
    w("| claim | paper says | metric | target | measured | verdict |")
    w("|---|---|---|---|---|---|")
    for v in [c for c in summary["claims"] if not c.get("method") and not c["scenario"].startswith("ur10")]:
        cmp = CMP[v["comparator"]]
        tol = f" ± {_fmt(v['tolerance'])}" if v["comparator"] in ("approx", "eq") and v["tolerance"] else ""
        w(f"| {v['id']} | {v['text']} | `{v['scenario']}`: `{v['metric']}` | {cmp} {_fmt(v['target'])}{tol} "
          f"| {_fmt(v['measured'])} | **{v['verdict']}** |")
    w("")
    core = [c for c in summary["claims"] if not c.get("method") and not c["scenario"].startswith("ur10")]
    n_fail = sum(v["verdict"] == "fails" for v in core)
    w(f"{len(core) - n_fail} of {len(core)} claims about figs. 4, 5 and 8 hold in the faithful simulation "
      "(the learning claims follow below, per method).")
    w("")
    if summary["disagreements"]:
        w("## Where the paper and the simulation disagree")
        w("")
        w("For each failing claim, each candidate explanation is swept on its own (all other "
          "parameters as in the paper). The table shows the setting whose result comes "
          "closest to the claim, and whether the claim would then hold. This explains; it "
          "does not tune: the scenarios above are unchanged.")
        w("")
        w("| claim | candidate | values swept | closest setting | measured there | claim holds there |")
        w("|---|---|---|---|---|---|")
        for cid, rows in summary["disagreements"].items():
            for row in rows:
                vals = ", ".join(_fmt(p["value"]) for p in row["points"])
                best = row["closest"]
                w(f"| {cid} | {row['label']} | {vals} | {_fmt(best['value'])} | {_fmt(best['measured'])} "
                  f"| {'yes' if best['holds'] else 'no'} |")
        w("")
        w("Every point of every sweep:")
        w("")
        for cid, rows in summary["disagreements"].items():
            w(f"- **{cid}**: " + "; ".join(
                f"{row['candidate']}: " + ", ".join(f"{_fmt(p['value'])}→{_fmt(p['measured'])}" for p in row["points"])
                for row in rows))
        w("")
        for key in ("sweep:controller.period", "sweep:environment.damping"):
            if key in figs:
                w(f"![{key}]({figs[key]})")
                w("")
        sc = results["paper-fig4"].scenario
        c, e = sc.controller, sc.environment
        damp = (1 + c.kp2) * e.damping + c.bf + sc.plant.friction
        stiff = (1 + c.kp2) * e.stiffness
        zeta = damp / (2 * math.sqrt(stiff * sc.plant.mass))
        w(f"Reading the numbers: with eqs. (2) and (3) as printed, the contact closed loop of "
          f"`paper-fig4` is M ẍ = (1 + k_p2)(F_d − k_e x − b_e ẋ) − b_f ẋ: stiffness "
          f"(1 + k_p2)·k_e = {stiff:.4g} N/m and damping (1 + k_p2)·b_e + b_f = {damp:.4g} N·s/m, "
          f"a damping ratio of {zeta:.3f}. The force feedback on the b_e·ẋ part of F_e acts as "
          f"damping that the paper's discussion leaves out; the continuous loop run here lost "
          f"contact {summary['scenarios']['paper-fig4']['contact_losses']} time(s).")
        w("")
    L_ = summary["learning"]
    w("## Impedance learning (figs. 6–8): `paper-fig8-learning`")
    w("")
    w(f"The learner is fed from the instant of first contact at 1 kHz; x_fd = F_d / max(k̂, k_min) "
      f"is updated at every sample and uses z₀ = [1000, 0] until then. The scenario's default "
      f"method is **{L_['default_method']}** (the best well-posed one, see the benchmark in the README). "
      f"`bfgs` is the paper's Algorithm 1 in its canonical reading: per-sample cost, z and B⁻¹ "
      f"carried over.")
    w("")
    cols = ("estimator_k", "estimator_b", "estimator_converged_s", "x_fd_converged_s", "peak_force_N",
            "settling_time_s", "contact_losses", "force_rms_vs_known_N", "position_rms_vs_known_m")
    w("| method | " + " | ".join(f"`{c}`" for c in cols) + " |")
    w("|---|" + "---|" * len(cols))
    for m, row in L_["methods"].items():
        w(f"| {m} | " + " | ".join(_fmt(row[c]) for c in cols) + " |")
    w("")
    w("`converged_s` counts from first contact until |k̂ − k_e| ≤ 1 % and |b̂ − b_e| ≤ 5 % hold to "
      "the end; — means never.")
    w("")
    w("![fig6](fig6_estimates.png)")
    w("")
    w("![fig7](fig7_x_fd.png)")
    w("")
    w("![fig8 learning](fig8_learning.png)")
    w("")
    w("| claim | method | measured | target | verdict |")
    w("|---|---|---|---|---|")
    for v in summary["claims"]:
        if v.get("method"):
            w(f"| {v['text']} | {v['method']} | {_fmt(v['measured'])} | ≤ {_fmt(v['target'])} | **{v['verdict']}** |")
    w("")
    U = summary["ur10"]
    w("## UR10 experiments in simulation (section 5.2, figs. 10–14)")
    w("")
    w("Speed mode at T = 0.01 s: v_cmd,k = v_cmd,k−1 + T·(F_c,k − F_k)/M with M = 10, k_p1 = 1000, "
      "k_d = 10, k_p2 = 10, approach at 0.03 m/s from 1 cm before the surface, learner z₀ = [50, 0]. "
      "The paper gives no k_e or b_e; the scenario files argue them (balloon k_e = 2000 N/m, "
      "b_e = 1 N·s/m; plate as seen through sensor and tool k_e = 1e5 N/m, b_e = 30 N·s/m). The "
      "`-real` variants add a 100 Hz force sensor (σ 0.1 N, 15 Hz low-pass), position and velocity "
      "noise, an 8 ms velocity lag, one period of command delay and speedL's default 0.25 m/s² "
      "acceleration limit.")
    w("")
    keys = ("peak_force_N", "post_impact_peak_N", "settling_time_s", "contact_losses", "final_force_N",
            "estimator_converged_s", "success")
    w("| case | variant | " + " | ".join(f"`{k}`" for k in keys) + " |")
    w("|---|---|" + "---|" * len(keys))
    for c, d in U["cases"].items():
        for var in ("ideal", "real"):
            w(f"| {c} | {var} | " + " | ".join(_fmt(d[var][k]) for k in keys) + " |")
    w("")
    for suf in ("", "-real"):
        for fn in (f"fig10_balloon{suf}.png", f"fig11_balloon_learning{suf}_k.png",
                   f"fig11_balloon_learning{suf}_xfd.png", f"fig13_plate{suf}.png",
                   f"fig14_plate_learning{suf}_k.png", f"fig14_plate_learning{suf}_xfd.png"):
            w(f"![{fn}]({fn})")
            w("")
    w("### Claims of section 5.2")
    w("")
    w("| claim | scenario | metric | target | measured | verdict |")
    w("|---|---|---|---|---|---|")
    for v in summary["claims"]:
        if v["scenario"].startswith("ur10"):
            w(f"| {v['text']} | `{v['scenario']}` | `{v['metric']}` | {CMP[v['comparator']]} {_fmt(v['target'])} "
              f"| {_fmt(v['measured'])} | **{v['verdict']}** |")
    w("")
    w("### How the results change with k_e (ideal variants)")
    w("")
    w("A case converges when the run completes and the force settles in the ±2 % band.")
    w("")
    for c, rows in U["ke_sweep"].items():
        ok = [r["k_e"] for r in rows if r["converges"]]
        span = f"converges for k_e in {{{', '.join(_fmt(k) for k in ok)}}} N/m" if ok else "converges for none"
        w(f"- **{c}**: {span}; " + "; ".join(
            f"{_fmt(r['k_e'])} → {'settles in ' + _fmt(r['settling_time_s']) + ' s' if r['converges'] else 'does not converge'}"
            f" (peak {_fmt(r['peak_force_N'])} N)" for r in rows))
    w("")
    w("### Which ingredient of the realistic variant matters")
    w("")
    w("Each ingredient alone, added to the ideal case:")
    w("")
    w("| case | " + " | ".join(lab for lab, _ in ABLATION) + " |")
    w("|---|" + "---|" * len(ABLATION))
    for c, rows in U["ablation"].items():
        w(f"| {c} | " + " | ".join(
            (f"settles in {_fmt(r['settling_time_s'])} s" if r["converges"] else "no convergence")
            + f", peak {_fmt(r['peak_force_N'])} N" for r in rows) + " |")
    w("")
    S = summary["stability"]
    w("## Stability of the linear modes")
    w("")
    w("Each linear mode is analysed exactly: the continuous closed loop by its eigenvalues, the "
      "sampled loops by the zero-order-hold (or speed-mode) discretisation with the actuator's lag "
      "and delay; contact modes with b_v frozen at 21 values over [0, min(λ·x_fd, b_v,max)]. "
      "`stable` requires every mode stable over the whole b_v range, which is conservative for "
      "λ > 0: the closed loop passes through large b_v only briefly.")
    w("")
    w("![stability map](stability_map.png)")
    w("")
    w("Largest stable control period (sampled force mode, every T' ≤ T stable): " + "; ".join(
        f"`{n}` {_fmt(t)} s" for n, t in S["largest_stable_T"].items()) + ".")
    w("")
    w("Stable k_e range of each UR10 case at T = 0.01 s (scan 1 N/m … 1e7 N/m, edges refined):")
    w("")
    for c, iv in S["ur10_stable_ke"].items():
        txt = ", ".join(f"[{_fmt(a)}, {_fmt(b) if math.isfinite(b) else '∞'}]" for a, b in iv) or "empty"
        w(f"- `{c}`: {txt} N/m")
    w("")
    w("Stable intervals of b_f, k_p2 and λ·x_fd (others as in the case), for several k_e:")
    w("")
    w("| case | k_e [N/m] | b_f | k_p2 | λ·x_fd |")
    w("|---|---|---|---|---|")
    for c, per in S["intervals"].items():
        for ke, iv in per.items():
            cell = {k: (", ".join(f"[{_fmt(a)}, {_fmt(b) if math.isfinite(b) else '∞'}]" for a, b in v) or "empty")
                    for k, v in iv.items()}
            w(f"| {c} | {_fmt(float(ke))} | {cell['bf']} | {cell['kp2']} | {cell['bv0']} |")
    w("")
    w("The paper's conditions, evaluated in SI units (they mix N/m with N·s/m and kg, so a change "
      "of units can change a verdict; they do not enter `stable`):")
    w("")
    conds = [(c["condition"], c["at"]) for c in next(iter(S["verdicts"].values()))["paper_conditions"]]
    w("| scenario | stable (exact) | " + " | ".join(f"{a} at {b}" for a, b in conds) + " |")
    w("|---|---|" + "---|" * len(conds))
    for n, v in S["verdicts"].items():
        w(f"| `{n}` | {'yes' if v['stable'] else 'no'} | " + " | ".join(
            f"{'holds' if c['holds'] else 'fails'} ({_fmt(c['lhs'], 3)} vs {_fmt(c['rhs'], 3)})"
            for c in v["paper_conditions"]) + " |")
    w("")
    w("## λ sweep (paper-fig8, b_f = 1)")
    w("")
    w("| λ [N·s/m²] | " + " | ".join(f"`{m}`" for m in SWEEP_METRICS) + " |")
    w("|---|" + "---|" * len(SWEEP_METRICS))
    for row in summary["lambda_sweep"]:
        w(f"| {_fmt(row['lam'])} | " + " | ".join(_fmt(row[m]) for m in SWEEP_METRICS) + " |")
    w("")
    w("![lambda sweep](lambda_sweep.png)")
    w("")
    w("## Notes")
    w("")
    w("- Eq. (7) prints |x − x_d|; eq. (9) and the text use x_fd = F_d/k_e. semidamp uses x_fd.")
    w("- Eq. (2) is bilateral as written: for x > 0 the force k_e x + b_e ẋ can be negative "
      "when the manipulator withdraws fast. `environment.unilateral = true` clamps it at 0.")
    w("- The force jump b_e·v at first touch is physics of the Kelvin–Voigt model and is "
      "included in `peak_force_N`; with v = 2 m/s it is 40 N for every controller, which is "
      "why the three peaks coincide.")
    w("")
    return "\n".join(L) + "\n"
