"""semidamp — virtual semi-active damping learning control (Wang et al., 2020) as software.

The main entry points::

    import semidamp
    scn = semidamp.load_scenario("paper-fig8", overrides={"controller.lam": 5e5})
    res = semidamp.simulate(scn)
    semidamp.contact_metrics(res)["peak_force_N"]
"""

from .analysis import compare_runs, contact_metrics, estimator_metrics
from .estimation import make_estimator
from .params import ParameterError, Scenario
from .scenarios import list_scenarios, load_scenario
from .sim import SimResult, simulate

__all__ = ["load_scenario", "list_scenarios", "simulate", "contact_metrics", "estimator_metrics",
           "compare_runs", "make_estimator", "Scenario", "SimResult", "ParameterError", "__version__"]
__version__ = "0.1.0"
