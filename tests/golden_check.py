"""Compare a ``metrics.json`` of ``semidamp reproduce`` against the golden file.

The golden file (``tests/golden/metrics.json``) is the output of ``make demo`` at the
commit before the redesign of issue 8. The rule:

- every number equals the golden one to 1e-9 relative (with an absolute floor of
  1e-12, below any meaningful N, m or s of these runs);
- booleans, strings and ``None`` compare exactly everywhere;
- runs that the stability analysis predicts unstable are chaotic: their numbers
  (counts included) may move with round-off, so paths under :func:`chaotic_paths` may
  move numerically (they are listed), but their booleans and verdicts may not;
- keys only in the new file are allowed (new figures); keys missing are not;
- numbers a later fix corrected are amended (``tests/golden/amended.json``: the fix's
  reason, and for each path the golden value it replaces and the corrected one; a path
  whose golden value is not the one recorded is an error), and those compare as above.

Usage: ``python -m tests.golden_check out/metrics.json`` prints every moved number
and exits 1 on a violation.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

GOLDEN = Path(__file__).parent / "golden" / "metrics.json"
#: Corrections of golden numbers by a later fix (path → value, and why).
AMENDED = Path(__file__).parent / "golden" / "amended.json"
RTOL, ATOL = 1e-9, 1e-12
#: Paths that differ by construction.
IGNORED = ("generated", "semidamp_version")
#: Numbers limited by round-off although their run is stable: the learner's b̂ of the
#: cumulative BFGS variant is fitted on samples where ẋ → 0 (its error against the true
#: b_e is ~1e-9 relative in the golden run itself), so a 1e-16 change of an event time
#: moves it at that level.
ILL_CONDITIONED: tuple[str, ...] = ("learning.methods.bfgs-cumulative.estimator_b",)


def chaotic_paths(golden: dict) -> list[str]:
    """Path prefixes of runs whose numbers may move with round-off, from the golden file:
    runs the stability analysis predicts unstable (``stability.verdicts``), sampled
    sweep points above the largest stable period of the section 5.1 gains
    (``stability.largest_stable_T``: the claims' reference runs are unstable there),
    UR10 sweep and ablation runs that do not converge, the realistic variants (none
    converges), and :data:`ILL_CONDITIONED` numbers."""
    out = list(ILL_CONDITIONED)
    st = golden.get("stability", {})
    for name, v in st.get("verdicts", {}).items():
        if not v["stable"]:
            out += [f"scenarios.{name}.", f"ur10.cases.{name}."]
    for case, d in golden.get("ur10", {}).get("cases", {}).items():
        if d["real"]["settling_time_s"] is None:
            out += [f"scenarios.{case}-real.", f"ur10.cases.{case}.real."]
    for part in ("ke_sweep", "ablation"):
        for case, rows in golden.get("ur10", {}).get(part, {}).items():
            out += [f"ur10.{part}.{case}[{i}]." for i, r in enumerate(rows) if not r["converges"]]
    t_stable = min(st.get("largest_stable_T", {}).values(), default=None)
    for cid, rows in golden.get("disagreements", {}).items():
        for i, row in enumerate(rows):
            if row["candidate"] == "controller.period" and t_stable is not None:
                out += [f"disagreements.{cid}[{i}].points[{j}]." for j, p in enumerate(row["points"])
                        if p["value"] > t_stable]
    return out


def amended(golden: dict) -> dict:
    """The golden numbers with the corrections of :data:`AMENDED` applied (in place)."""
    for path, change in json.loads(AMENDED.read_text())["values"].items():
        keys = [int(i) if i else k for k, i in re.findall(r"([^.\[\]]+)|\[(\d+)\]", path)]
        node = golden
        for k in keys[:-1]:
            node = node[k]
        if node[keys[-1]] != change["was"]:
            raise ValueError(f"amended path {path}: the golden value is {node[keys[-1]]!r}, "
                             f"the amendment replaces {change['was']!r}")
        node[keys[-1]] = change["now"]
    return golden


def _walk(golden, new, path, out):
    if isinstance(golden, dict):
        if not isinstance(new, dict):
            out.append(("type", path, golden, new))
            return
        for k, v in golden.items():
            p = f"{path}.{k}" if path else str(k)
            if p in IGNORED:
                continue
            if k not in new:
                out.append(("missing", p, v, None))
                continue
            _walk(v, new[k], p, out)
        return
    if isinstance(golden, list):
        if not isinstance(new, list) or len(new) != len(golden):
            out.append(("length", path, golden, new))
            return
        for i, (a, b) in enumerate(zip(golden, new)):
            _walk(a, b, f"{path}[{i}]", out)
        return
    if isinstance(golden, bool) or golden is None or isinstance(golden, str):
        if golden != new:
            out.append(("exact", path, golden, new))
        return
    if isinstance(golden, (int, float)):
        if isinstance(new, bool) or not isinstance(new, (int, float)):
            out.append(("exact", path, golden, new))
            return
        a, b = float(golden), float(new)
        if math.isnan(a) and math.isnan(b):
            return
        if a == b or abs(a - b) <= RTOL * max(abs(a), abs(b)) + ATOL:
            return
        out.append(("number", path, golden, new))
        return
    if golden != new:
        out.append(("exact", path, golden, new))


def _tied_choice(diff, golden) -> bool:
    """True for a sweep's ``closest`` setting that moved to another setting tied with it
    to round-off (distances within :data:`RTOL`): which of equals is named is not a
    result. The report names the first of them; the golden file named whichever was
    smaller in the last bit."""
    kind, path, _, new = diff
    if kind != "exact" or not path.startswith("disagreements.") or not path.endswith(".closest.value"):
        return False
    cid, rest = path[len("disagreements."):].split("[", 1)
    row = golden["disagreements"][cid][int(rest.split("]", 1)[0])]
    dists = [p["distance"] for p in row["points"] if p["distance"] is not None]
    if not dists:
        return False
    dmin = min(dists)
    tied = [p["value"] for p in row["points"]
            if p["distance"] is not None and p["distance"] <= dmin + RTOL * abs(dmin) + ATOL]
    return len(tied) > 1 and new in tied


def differences(new: dict, golden: dict | None = None) -> tuple[list, list]:
    """(violations, moved): each a list of (kind, path, golden, new).

    ``moved`` are numeric differences in chaotic runs (:func:`chaotic_paths`; allowed,
    reported);
    ``violations`` are everything else.
    """
    golden = amended(json.loads(GOLDEN.read_text())) if golden is None else golden
    diffs: list = []
    _walk(golden, new, "", diffs)
    diffs = [d for d in diffs if not _tied_choice(d, golden)]
    prefixes = tuple(chaotic_paths(golden))
    moved = [d for d in diffs if d[0] == "number" and (d[1] + ".").startswith(prefixes)]
    violations = [d for d in diffs if d not in moved]
    return violations, moved


def main(argv=None) -> int:
    """Command line: compare a metrics.json file with the golden file."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m tests.golden_check METRICS.json", file=sys.stderr)
        return 2
    new = json.loads(Path(argv[0]).read_text())
    violations, moved = differences(new)
    for kind, path, a, b in moved:
        print(f"moved (chaotic run): {path}: {a!r} -> {b!r}")
    for kind, path, a, b in violations:
        print(f"DIFFERS ({kind}): {path}: {a!r} -> {b!r}")
    print(f"golden check: {len(violations)} violations, {len(moved)} numbers moved in chaotic runs")
    return 1 if violations else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
