import hashlib
import os
import pathlib
import shutil

# numba's disk cache checks only the source file of the function it caches, not those of the
# functions compiled into it (batch.lanes.run_lanes holds sampled.drive, tight.tight, ...): an
# edit to one of those would leave a stale kernel. The tests' cache is keyed by every source file.
_SRC = pathlib.Path(__file__).resolve().parents[1] / "src" / "semidamp"
if _SRC.is_dir() and "NUMBA_CACHE_DIR" not in os.environ:
    _key = hashlib.sha1(b"".join(f.read_bytes() for f in sorted(_SRC.rglob("*.py")))).hexdigest()[:16]
    _root = _SRC.parents[1] / ".numba-cache"
    for _old in (_root.iterdir() if _root.is_dir() else []):
        if _old.name != _key:
            shutil.rmtree(_old, ignore_errors=True)
    os.environ["NUMBA_CACHE_DIR"] = str(_root / _key)

# semidamp's matrices are 2×2 to 5×5: BLAS threads only contend on a busy machine. matplotlib
# below loads NumPy before semidamp could set this, so set it here, first.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import matplotlib  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# deterministic property tests: the same examples on every run and machine
settings.register_profile("semidamp", derandomize=True, print_blob=True)
settings.load_profile("semidamp")

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def paper_runs():
    """The three paper scenarios, simulated once per test session."""
    import semidamp as sd
    return {n: sd.simulate(sd.load_scenario(n)) for n in ("paper-fig4", "paper-fig5", "paper-fig8")}
