import os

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
