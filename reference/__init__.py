"""Independent references for semidamp, owned by neither the tests nor the benchmarks.

Code here is written directly from the paper's equations with scipy and shares no
code with semidamp's simulator (only the scenario parameters). The tests use it as an
oracle, the benchmarks as a peer; neither imports the other. It is not installed with
semidamp: import it from the repository root (``pytest`` and ``python -m benchmarks.X``
both put the root on ``sys.path``).

Modules
-------
ivp
    The hybrid system of eqs. (1)–(3), (9) with ``scipy.integrate.solve_ivp`` and
    terminal contact/release events (:func:`~reference.ivp.reference_run`).
"""
