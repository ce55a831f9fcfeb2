# Every target creates .venv on a fresh machine; nothing outside the repo is needed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# numba's on-disk cache does not notice edits to a kernel's callees in other modules:
# key the cache folder by the source of every package with kernels (saferad, sim, agents)
# so an edit always recompiles.
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache/$(shell find saferad sim agents -name '*.py' | LC_ALL=C sort | xargs cat | sha1sum | cut -c1-12)
export MPLBACKEND := Agg

.PHONY: venv test lint demo bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# radar-scenes: the official RadarScenes reader, for interoperability tests; its declared
# GUI dependencies (PySide6, ~1 GB) are not needed by the reader, hence --no-deps.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/python -m pip install --quiet --no-deps 'radar-scenes>=1.0'
	touch $(STAMP)

venv: $(STAMP)

lint: venv
	$(BIN)/ruff check saferad sim agents scenarios tests benchmarks

test: venv lint
	$(BIN)/python -m pytest

demo: venv
	$(BIN)/saferad demo --out demo_out

bench: venv
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis .numba_cache demo_out
	find . -name __pycache__ -prune -exec rm -rf {} +
