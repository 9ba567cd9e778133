# Two entry points, each doing all the set-up on a fresh machine (see README).
PYTHON ?= python3
VENV   ?= .venv
OUT    ?= results
BIN    := $(VENV)/bin

.PHONY: results test fuzz clean

# The main job's environment: the project and its run-time dependencies only (pip install -e .).
$(BIN)/.installed-main: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e .
	touch $@

# The test environment: the same plus the test extras (pytest, hypothesis, libcosimpy, dask, ziglang).
$(BIN)/.installed: $(BIN)/.installed-main
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# The report's rig sweeps (its long runs) run with the native FMUs; its section "The two FMU runtimes" reruns each
# of them, shortened, with both runtimes and shows that they agree.
NATIVE_SCENARIOS ?= fig02_amplitude_dependence fig03_channel_area fig04_channel_length fig08_k22_k33 fig09_designs

# Main job: build the FMUs (pythonfmu and native) into build/, then run the paper's scenarios into $(OUT)/.
results: $(BIN)/.installed-main
	$(BIN)/python build_fmus.py --out build/fmus
	$(BIN)/python build_fmus.py --runtime native --out build/fmus-native
	$(BIN)/fmu-mount reproduce -o $(OUT) --fmu-dir build/fmus \
	    $(foreach s,$(NATIVE_SCENARIOS),--fmu-dir-for $(s)=build/fmus-native)

# Test suite (pytest), the command .ci/run executes.  pytest-xdist, one unit of work per module except the
# slow tests that need no module fixture, the units with a slow test first (tests/conftest.py).
test: $(BIN)/.installed
	$(BIN)/python -m pytest -q -n auto --dist loadgroup --no-loadscope-reorder

# libFuzzer (clang, ASan + UBSan) over FMI 2.0 and 3.0 call scripts of each native model, FUZZ_SECONDS per
# target (6 targets); findings go to build/fuzz/ (tests/fuzz/harness.py)
FUZZ_SECONDS ?= 60
fuzz: $(BIN)/.installed
	$(BIN)/python -m tests.fuzz.harness fuzz --seconds $(FUZZ_SECONDS)

clean:
	rm -rf $(VENV) build $(OUT)
