PYTHON ?= python
# numba's cache does not notice when a called function in another file changes:
# after re-deriving, drop the cached machine code of generated/ and stewart_sim/.
CLEAN_NUMBA_CACHE = find generated stewart_sim -name '*.nbi' -delete -o -name '*.nbc' -delete

.PHONY: derive check-generated test bench experiments clean-cache

derive:
	$(PYTHON) -m derive
	$(CLEAN_NUMBA_CACHE)

check-generated:
	$(PYTHON) -m derive --check

test:
	$(PYTHON) -m pytest -q

bench:
	$(PYTHON) -m benchmarks

experiments:
	stewart-sim experiments --out results

clean-cache:
	$(CLEAN_NUMBA_CACHE)
