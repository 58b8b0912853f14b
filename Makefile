# Two commands for a fresh machine: `make run` and `make test`. Both build ./.venv on demand;
# `make test` also installs Debian's chromium (the designer's browser test) and Godot 3 (the
# game-engine test of the exports) when they are missing.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# The package's bytecode written beside its sources, as an installed wheel has it: Python reads
# a current .pyc even under PYTHONDONTWRITEBYTECODE=1 (which only stops it writing one), so the
# command line's start does not compile the ~60 modules it imports from source (0.12-0.3 s of
# `freewalk walk`). A .pyc is checked against its source's time and size: an edited module is
# compiled from source again until the next `make`.
BYTECODE = $(PY) -m compileall -q src/freewalk

.PHONY: run test lint kernels bench docs clean browser

NODE_STAMP := node_modules/.installed
TEST_STAMP := $(VENV)/.installed-test

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,designer]'
	$(BYTECODE)
	touch $(STAMP)

# The test clients: Blender as a Python module (bpy) and the other heavy checkers.
$(TEST_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,blender]'
	touch $(TEST_STAMP)

# npm packages (three.js for the designer page, the Khronos glTF validator for the tests).
$(NODE_STAMP): package.json
	npm install --no-audit --no-fund --loglevel=error
	touch $(NODE_STAMP)

# Debian's chromium for the designer's browser test (tests/test_designer_browser.py, which
# reads FREEWALK_CHROMIUM too). Installed with apt-get, through sudo unless make runs as root.
CHROMIUM ?= $(or $(FREEWALK_CHROMIUM),/usr/bin/chromium)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

$(CHROMIUM):
	$(SUDO) apt-get update -q
	$(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium
	test -x $(CHROMIUM)

browser: $(CHROMIUM)

# Debian's Godot 3 (editor, headless server) and a virtual X server for the game-engine test
# of the exports (tests/test_godot.py).
GODOT ?= /usr/bin/godot3-server

$(GODOT):
	$(SUDO) apt-get update -q
	$(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -q godot3 godot3-server xvfb
	test -x $(GODOT)

run: $(STAMP) $(NODE_STAMP)
	$(VENV)/bin/freewalk design

lint: $(TEST_STAMP)
	$(VENV)/bin/ruff check src tests bench scripts
	$(VENV)/bin/mypy src tests bench scripts

# Every numba kernel compiled into its on-disk cache (and checked: none missing), so that no
# test compiles one (a fresh clone: about 3 minutes of one core; a warm cache: 4 s), and the
# package's bytecode brought up to date (BYTECODE, above).
kernels: $(STAMP)
	$(BYTECODE)
	$(PY) scripts/compile_kernels.py

# The lint and the kernels' compilation side by side (mypy keeps one core busy, numba's
# compiler the other); either failing stops the tests.
test: $(TEST_STAMP) $(NODE_STAMP) $(CHROMIUM) $(GODOT)
	$(MAKE) --no-print-directory -j2 lint kernels
	$(VENV)/bin/pytest -q

bench: $(STAMP)
	for b in bench/bench_*.py; do $(PY) $$b || exit 1; done

docs: $(STAMP)
	$(PY) scripts/make_validation.py

clean:
	rm -rf $(VENV) out
