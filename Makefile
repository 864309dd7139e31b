# Everything runs inside a local virtual environment, .venv (git-ignored).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install demo test lint docs bench view mutation clean

install: $(STAMP)

# The build requirements go into the venv and the build is not isolated: the core's build
# directory (build/editable) is kept, so a change to cpp/ recompiles only what it touches.
$(STAMP): pyproject.toml CMakeLists.txt $(wildcard cpp/*)  # the compiled core: rebuilt when they change
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/python -c "import tomllib; print(*tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires'], sep='\n')" | xargs $(BIN)/pip install --quiet
	command -v cmake >/dev/null || $(BIN)/pip install --quiet "cmake>=3.18"  # as an isolated build would
	command -v ninja >/dev/null || $(BIN)/pip install --quiet ninja
	$(BIN)/pip install --quiet --no-build-isolation -e ".[viewer,mujoco,ray,ros,docs,test]"
	touch $(STAMP)

demo: install
	$(BIN)/flyswatter swat --fly 0.5 0.5 0.5 --basket 2 -2 0

test: install
	$(BIN)/python -m pytest -q -n auto --dist loadfile  # one file per worker: its fixtures built once

lint: install
	$(BIN)/ruff check src tests bench examples
	$(BIN)/ruff format --check src tests bench examples
	$(BIN)/mypy

docs: install
	$(BIN)/sphinx-build -W --keep-going -b html docs docs/_build/html

bench: install  # the compiled core's table (docs/results.md); bench/ has the other studies
	$(BIN)/python bench/bench_core.py

view: install
	$(BIN)/flyswatter view

# Mutation testing of the safety and success rules ([tool.mutmut] in pyproject.toml); long:
# outside CI. `mutmut results` lists the survivors, `mutmut show NAME` one of them.
mutation: install
	$(BIN)/mutmut run
	$(BIN)/mutmut results

clean:
	rm -rf $(VENV) build dist src/*.egg-info src/*.so .pytest_cache .ruff_cache .hypothesis docs/_build docs/_api mutants
