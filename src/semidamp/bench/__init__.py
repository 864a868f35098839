"""``semidamp bench-control``: every controller, tuned alike, on the same cases (issue 12).

=========== ==============================================================
module      contents
=========== ==============================================================
``cases``   the grid, the loop classes, the contestants, the tuning split
``tuning``  search spaces, the run cost, the tuner (``sweeps.search.minimise``)
``run``     one run → a row; the suite (tune, evaluate, reference scan)
``goal``    the goal line and each case's winner
``report``  report.md, results.parquet (or .csv), figures, the JSON summary
``command`` the CLI subcommand
=========== ==============================================================
"""

from __future__ import annotations

from .cases import CONTESTANTS, GRID, LOOP_CLASSES, QUICK_GRID, Case, make_cases, split_cases
from .goal import REFERENCE_BF, goal_met, winners
from .run import SuiteResult, evaluate, run_rows, run_suite
from .tuning import SPACES, Dim, Tuned, run_cost, tune_contestant

__all__ = ["CONTESTANTS", "GRID", "LOOP_CLASSES", "QUICK_GRID", "Case", "make_cases", "split_cases", "REFERENCE_BF",
           "goal_met", "winners", "SuiteResult", "evaluate", "run_rows", "run_suite", "SPACES", "Dim",
           "Tuned", "run_cost", "tune_contestant"]
