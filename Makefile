PYTHON ?= python

.PHONY: derive check-generated check lint docs test bench experiments clean-cache

# numba caches each module's compiled code into a folder keyed by that module and the modules it
# imports (stewart_sim/core/compiled.py), so re-deriving or an edit needs no cache clean-up.
derive:
	$(PYTHON) -m stewart_sim.derive

check-generated:
	$(PYTHON) -m stewart_sim.derive --check

# lint, formatting, types and the import contracts (fast: run before the tests), then the docs
check: lint docs

lint:
	$(PYTHON) -m ruff check stewart_sim derive tests benchmarks
	$(PYTHON) -m ruff format --check stewart_sim derive tests benchmarks
	$(PYTHON) -m mypy
	$(PYTHON) -c "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"

docs:
	$(PYTHON) -m sphinx -E -W --keep-going -q -b html docs/api docs/_build/html

# the gates first (seconds), then the test suite on every core (pytest-xdist), the generated-code
# check included
test: lint
	$(PYTHON) -m pytest -q -n auto

bench:
	$(PYTHON) -m benchmarks

experiments:
	stewart-sim experiments --out results

clean-cache:
	$(PYTHON) -c "import shutil, stewart_sim.core.compiled as c; shutil.rmtree(c.cache_root(), ignore_errors=True); print('removed', c.cache_root())"
