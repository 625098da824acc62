PYTHON ?= python

.PHONY: derive check-generated test bench experiments clean-cache

# numba caches into a folder keyed by the generated code and the compiled runtime modules
# (stewart_sim/compiled_cache.py), so re-deriving needs no cache clean-up.
derive:
	$(PYTHON) -m stewart_sim.derive

check-generated:
	$(PYTHON) -m stewart_sim.derive --check

test:
	$(PYTHON) -m pytest -q

bench:
	$(PYTHON) -m benchmarks

experiments:
	stewart-sim experiments --out results

clean-cache:
	$(PYTHON) -c "import shutil, stewart_sim.compiled_cache as c; shutil.rmtree(c.cache_root(), ignore_errors=True); print('removed', c.cache_root())"
