# The course's two commands: `make lab` (the course in JupyterLab, on the
# simulated Teachmover) and `make test` (the whole test suite, as CI runs it).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: lab test test-random mutate lint bench clean

# The numeric environments nbval runs in besides the default: OpenBLAS' Sandy Bridge kernel on one
# thread, and its oldest x86-64 kernel with numpy's AVX2 and AVX-512 loops switched off.
NUMERIC_ENVS := "OPENBLAS_CORETYPE=Sandybridge OPENBLAS_NUM_THREADS=1" \
	"OPENBLAS_CORETYPE=Prescott NPY_DISABLE_CPU_FEATURES=X86_V3,X86_V4,AVX512_ICL,AVX512_SPR"

# The venv is (re)installed when pyproject.toml or constraints.txt changes.
# constraints.txt pins the versions the notebooks' saved outputs were made
# with (SymPy prints, matplotlib draws, numpy rounds): nbval compares them.
$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

# Jupyter refuses to run as root unless told (containers, lab machines): tell it then only.
AS_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root)

# The course's own JupyterLab configuration (jupyter/): no news prompt, no update checks.
LAB_CONFIG := $(CURDIR)/jupyter

lab: $(STAMP)
	JUPYTER_CONFIG_PATH=$(LAB_CONFIG)$(if $(JUPYTER_CONFIG_PATH),:$(JUPYTER_CONFIG_PATH)) \
	  $(BIN)/jupyter lab --notebook-dir=notebooks --ServerApp.ip=127.0.0.1 $(AS_ROOT)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# Each pytest run ends with its 15 slowest steps: where a slower CI run spent its time.
test: lint
	$(BIN)/python -m pytest --durations=15 tmlib tests README.md --ignore=tests/browser
	$(BIN)/python -m pytest --durations=15 tests/browser
	@# nbval three times, each in another numeric environment: the same saved outputs must
	@# pass with another BLAS kernel and with numpy's SIMD narrowed to SSE4.2, as on other CPUs
	for numeric in "" $(NUMERIC_ENVS); do \
	  env $$numeric $(BIN)/python -m benchmarks.numeric_env && \
	  env $$numeric $(BIN)/python -m pytest -o addopts="" --nbval --nbval-sanitize-with notebooks/sanitize.cfg notebooks || exit 1; \
	done

# The property tests with fresh random examples, five times as many as make test's fixed
# draw (the "random" hypothesis profile of tests/conftest.py): a search, not a gate.
test-random: $(STAMP)
	$(BIN)/python -m pytest tmlib tests --ignore=tests/browser --hypothesis-profile=random

# Mutation testing of the safety-critical modules, one module at a time, MUTATE_JOBS mutants
# at once (1 on a shared machine; 2 on two quiet cores), then the score per module less the
# equivalent mutants (mutation/score.py; goal 90 %). Not in CI: it takes hours the first time,
# as mutmut reruns only what changed later. The rest of [tool.mutmut]'s only_mutate joins the
# list when their tests are in its selection. tmlib/drawing/planning.py (1297 mutants): 73 min
# with MUTATE_JOBS=2 at load 3-5 (at load 12-20 and one at a time, 1.5-4 a minute).
# tmlib/kinematics.py (874 mutants): 71 min at load 11-17 with the selection cut to the tests
# that call it directly (test_kinematics, test_limits, test_dh, test_numerical_ik, test_velocity);
# the full selection adds test_drawing (114 s alone) to every survivor of cart_cmd.
# tmlib/protocol.py (423 mutants) took 15 min and tmlib/sim/firmware.py (685) 53 min at load
# 11-20 (two of its mutants loop forever and wait out mutmut's CPU limit).
# tmlib/course/check.py: 720 mutants, 34 min for a first run at load 15-26 (its tests in this
# process, an in-process IPython kernel included).
# tmlib/course/grade.py is not in the list yet: 1554 mutants; the kernel-free tests
# (test_grade_results) ran them in 10 min at load 2-5 and kill 37 %; with test_grade_kernel
# (tiny notebooks in a real, sandboxed kernel, 55 s) mutmut gets through 3-5 a minute at load
# 3-5, so a first run takes 4-6 hours.
MUTATE_JOBS ?= 1
MUTATE_MODULES := tmlib/joints.py tmlib/speed/controllers.py tmlib/speed/fuzzy.py \
	tmlib/kinematics.py tmlib/drawing/planning.py \
	tmlib/protocol.py tmlib/sim/firmware.py \
	tmlib/course/check.py
mutate: $(STAMP)
	for module in $(MUTATE_MODULES); do \
	  name=$$(echo $${module%.py} | tr / .); \
	  $(BIN)/mutmut run --max-children $(MUTATE_JOBS) "$$name.*" || exit 1; \
	done
	$(BIN)/python -m mutation.score $(MUTATE_MODULES)

bench: $(STAMP)
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis mutants
