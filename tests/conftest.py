import os

import matplotlib
import pytest
from hypothesis import settings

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
