"""semidamp's benchmarks: each prints its rows as ratios against a peer measured in the same run.

Run from the repository root, e.g. ``python -m benchmarks.bench_loops`` (``make bench``).
Shared timing and reporting helpers live in :mod:`benchmarks._common`, the compiled
peers in :mod:`benchmarks._compiled`.

Importing this package pins BLAS to one thread before any benchmark loads NumPy: the
matrices are tiny, so on a shared 2-core machine extra BLAS threads only contend, and
both sides of every comparison (and every subprocess they start) get the same setting.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
