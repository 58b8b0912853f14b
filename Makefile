# Two commands for a fresh machine: `make run` and `make test`. Both build ./.venv on demand.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test lint bench docs clean

NODE_STAMP := node_modules/.installed
TEST_STAMP := $(VENV)/.installed-test

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,designer]'
	touch $(STAMP)

# The test clients: Blender as a Python module (bpy) and the other heavy checkers.
$(TEST_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,blender]'
	touch $(TEST_STAMP)

# npm packages (three.js for the designer page, the Khronos glTF validator for the tests).
$(NODE_STAMP): package.json
	npm install --no-audit --no-fund --loglevel=error
	touch $(NODE_STAMP)

run: $(STAMP) $(NODE_STAMP)
	$(VENV)/bin/freewalk design

lint: $(TEST_STAMP)
	$(VENV)/bin/ruff check src tests bench scripts
	$(VENV)/bin/mypy src

test: lint $(TEST_STAMP) $(NODE_STAMP)
	$(VENV)/bin/pytest -q

bench: $(STAMP)
	for b in bench/bench_*.py; do $(PY) $$b || exit 1; done

docs: $(STAMP)
	$(PY) scripts/make_validation.py

clean:
	rm -rf $(VENV) out
