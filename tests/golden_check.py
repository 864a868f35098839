"""Compare a ``metrics.json`` of ``semidamp reproduce`` against the golden file.

The golden file (``tests/golden/metrics.json``) is the output of ``make demo`` at the
commit before the redesign of issue 8. The rule:

- every number equals the golden one to 1e-9 relative (with an absolute floor of
  1e-12, below any meaningful N, m or s of these runs);
- booleans, strings, ``None`` and integers used as counts compare exactly, except
  at paths listed in :data:`CHAOTIC` for numbers;
- runs that the stability analysis predicts unstable are chaotic: their numbers may
  move with round-off, so paths matching :data:`CHAOTIC` may move numerically (they
  are listed), but their booleans and verdicts may not;
- keys only in the new file are allowed (new figures); keys missing are not.

Usage: ``python -m tests.golden_check out/metrics.json`` prints every moved number
and exits 1 on a violation.
"""

from __future__ import annotations

import fnmatch
import json
import math
import sys
from pathlib import Path

GOLDEN = Path(__file__).parent / "golden" / "metrics.json"
RTOL, ATOL = 1e-9, 1e-12
#: Paths that differ by construction.
IGNORED = ("generated", "semidamp_version")
#: Paths (fnmatch patterns) of runs predicted unstable, whose numbers may move with round-off.
CHAOTIC: tuple[str, ...] = ()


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


def differences(new: dict, golden: dict | None = None) -> tuple[list, list]:
    """(violations, moved): each a list of (kind, path, golden, new).

    ``moved`` are numeric differences at :data:`CHAOTIC` paths (allowed, reported);
    ``violations`` are everything else.
    """
    golden = json.loads(GOLDEN.read_text()) if golden is None else golden
    diffs: list = []
    _walk(golden, new, "", diffs)
    moved = [d for d in diffs if d[0] == "number" and any(fnmatch.fnmatchcase(d[1], p) for p in CHAOTIC)]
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
