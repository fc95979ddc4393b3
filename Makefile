# quatconv: `make demo` runs the main job on a bundled fixture, `make test` runs the whole suite.
# Both create .venv themselves; `make test` also installs the Khronos glTF-Validator and three.js from npm.
# `make test-fast` runs the unit and cli tiers only (tests/unit, tests/cli), which need no Node and start
# no child process.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
VALIDATOR := tools/validator/node_modules/gltf-validator/package.json
GLTFPACK := bench/node_modules/gltfpack/package.json
THREE := tests/consumers/node_modules/three/package.json
FUZZ_EXAMPLES ?= 20000

.PHONY: demo test test-fast fuzz lint format bench docs clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Stamp files: reinstall when pyproject.toml, setup.py or the C walk (quatconv/core/_walk.c, built into
# quatconv/core/_walk*.so by the install) change. gcc and the Python headers are optional: without them the
# install still succeeds and reduction runs on the numpy walk (quatconv/core/_walk_numpy.py, slower); the
# test suite compares the two walks, so `make test` needs the compiled one.
# compileall: an editable install has no bytecode, and environments that set PYTHONDONTWRITEBYTECODE
# would recompile quatconv on every run (about 80 ms of a small conversion here).
$(VENV)/.installed: pyproject.toml setup.py quatconv/core/_walk.c | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/python -m compileall -q quatconv
	touch $@

# The dask extra too: the e2e tier runs a real dask.distributed cluster (tests/e2e/test_dask.py); the unit
# and cli tiers (`make test-fast`) run without it.
$(VENV)/.installed-test: pyproject.toml setup.py constraints.txt quatconv/core/_walk.c | $(BIN)/python
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test,bench,dask]'
	$(BIN)/python -m compileall -q quatconv
	touch $@ $(VENV)/.installed

$(VALIDATOR): tools/validator/package.json tools/validator/package-lock.json
	cd tools/validator && npm ci --no-audit --no-fund --loglevel=error
	touch $@

# three.js (npm, pinned): tests/consumers/play.js plays every output in GLTFLoader + AnimationMixer.
$(THREE): tests/consumers/package.json tests/consumers/package-lock.json
	cd tests/consumers && npm ci --no-audit --no-fund --loglevel=error
	touch $@

# gltfpack (npm, a WebAssembly build run with node): the competitor in the benchmark's glTF part.
$(GLTFPACK): bench/package.json bench/package-lock.json
	cd bench && npm ci --no-audit --no-fund --loglevel=error
	touch $@

demo: $(VENV)/.installed
	@mkdir -p build
	$(BIN)/quatconv convert fixtures/door_euler.csv -o build/demo.glb --euler XYZ --degrees --fps 30
	@echo "wrote build/demo.glb (open it in any glTF viewer)"

# Every tier; QUATCONV_REQUIRE_NODE=1 makes a missing validator or three.js an error in the unit and cli
# tiers too, so nothing is left unchecked because npm did not run (tests/conftest.py).
test: $(VENV)/.installed-test $(VALIDATOR) $(THREE)
	QUATCONV_REQUIRE_NODE=1 $(BIN)/python -m pytest

# The unit and cli tiers, without npm: they validate their glTF outputs only if the validator and
# three.js happen to be installed (tests/cli/test_tiers.py holds them to starting no process). Tests
# marked slow (a million keys through the numpy walk) run in `make test` only, and the others draw fewer
# hypothesis examples on shorter seeded tracks (tests/fast_tier.py). PYTHONDONTWRITEBYTECODE is cleared:
# pytest keeps its assert-rewritten test modules in __pycache__ only when it may write bytecode, and
# without them every run rewrites the 190 modules again (about 3.5 s).
test-fast: $(VENV)/.installed-test
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest tests/unit tests/cli -q -m "not slow"

# The picture in docs/plot.md: the arm fixture against its conversion resampled at 3 fps (`make docs/plot.png`).
docs/plot.png: fixtures/arm_quat.csv quatconv/convert/plotting.py quatconv/core/curves.py | $(VENV)/.installed-test
	@mkdir -p build docs
	$(BIN)/quatconv convert fixtures/arm_quat.csv -o build/arm3.glb --fps 3 -q
	$(BIN)/quatconv plot fixtures/arm_quat.csv --compare build/arm3.glb --only elbow -o $@
# The picture in docs/bvh.md: the figure convert writes for the CMU walk, posed at six times (`make docs/bvh.png`).
docs/bvh.png: tests/data/bvh/pybvh_cmu_12_01_walk.bvh quatconv/convert/posing.py quatconv/convert/figure_drawing.py quatconv/core/pose.py | $(VENV)/.installed-test
	@mkdir -p build docs
	$(BIN)/quatconv convert tests/data/bvh/pybvh_cmu_12_01_walk.bvh -o build/walk.glb -q
	cd build && ../$(BIN)/quatconv plot walk.glb --figure -o ../$@
# The fuzz tests with a longer budget (FUZZ_EXAMPLES per harness; the suite runs a fixed smaller one):
# file contents (test_fuzz.py), and the command line's file-system layouts and option values (test_fuzz_cli.py).
fuzz: $(VENV)/.installed-test $(VALIDATOR) $(THREE)
	QUATCONV_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/python -m pytest tests/e2e/test_fuzz.py tests/e2e/test_fuzz_cli.py -q

# ruff (its C901 check holds every function to complexity 15, see pyproject.toml) and mypy on the package.
lint: $(VENV)/.installed-test
	$(BIN)/ruff check quatconv tests bench fixtures tools
	$(BIN)/ruff format --check quatconv tests bench fixtures tools
	$(BIN)/mypy

format: $(VENV)/.installed-test
	$(BIN)/ruff format quatconv tests bench fixtures tools
	$(BIN)/ruff check --fix quatconv tests bench fixtures tools

# docs/cli.md, the CLI reference, from the --help of every command (tests/test_cli_reference.py checks it).
docs: $(VENV)/.installed
	$(BIN)/python tools/cli_reference.py

bench: $(VENV)/.installed-test $(VALIDATOR) $(GLTFPACK)
	$(BIN)/python -m compileall -q quatconv
	$(BIN)/python bench/run.py

clean:
	rm -rf build .pytest_cache .hypothesis quatconv/core/_walk*.so
	rm -f $(VENV)/.installed $(VENV)/.installed-test  # the next make reinstalls, and so rebuilds _walk
