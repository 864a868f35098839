# Every target bootstraps .venv from nothing (python3 -m venv + pip install).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test bench batch-check fuzz clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,ur,mujoco,dask,sweep]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/semidamp reproduce --out out/
	$(BIN)/python -m tests.golden_check out/metrics.json

# both cores: one test file per worker process (its module fixtures built once)
test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -n 2 --dist loadfile

bench: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_simulate
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_estimators
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_loops
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_metrics
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_metrics_dense
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_continuous_corners
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_startup
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_propagate
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_runner
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_twin
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_sweep
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_sweep_api
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m benchmarks.bench_batch_speed

# the batched kernels against the scalar path on all 1,000 seeded scenarios of each
batch-check: $(STAMP)
	BATCH_N=1000 MPLBACKEND=Agg $(BIN)/python -m pytest -q -n 2 --dist loadfile tests/test_batch.py tests/test_batch_speed.py

# the property fuzz of tests/test_fuzz.py with ten times the CI examples (~110,000)
fuzz: $(STAMP)
	FUZZ_SCALE=10 MPLBACKEND=Agg $(BIN)/python -m pytest -q tests/test_fuzz.py

clean:
	rm -rf $(VENV) out build src/*.egg-info .numba-cache
