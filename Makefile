# Two entry points, each doing all the set-up on a fresh machine (see README).
PYTHON ?= python3
VENV   ?= .venv
OUT    ?= results
BIN    := $(VENV)/bin

.PHONY: results test clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# Main job: build the FMUs, then run the paper's scenarios into $(OUT)/.
results: $(BIN)/.installed
	$(BIN)/python build_fmus.py --out build/fmus
	$(BIN)/fmu-mount reproduce -o $(OUT) --fmu-dir build/fmus

# Test suite (pytest), the command .ci/run executes.
test: $(BIN)/.installed
	$(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) build $(OUT)
