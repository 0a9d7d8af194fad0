# The two commands of the README.  Each sets up its own virtual environment (.venv) first.
#   make run   - the main job on the shipped default scenario (generate, verify, simulate) -> report/
#   make test  - the test suite, in parallel on the machine's cores (the setup installs the extras the
#                tests need: test, rotorpy, campaign)
#   make test-fast - the quick tier (see tests/README.md)
PYTHON ?= python3
VENV   := .venv
STAMP  := $(VENV)/.installed

.PHONY: run test test-fast setup clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e '.[test,rotorpy,campaign]'
	touch $(STAMP)

setup: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/fxtsym run --out report

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q -n auto

# a quicker tier (3 min on 2 cores against 9 for the whole suite; the 60 s aim is not reached yet): every
# subpackage's unit tests, without the tests marked slow, qemu, rotorpy or dask (pyproject.toml lists the markers); CI runs the whole suite (make test)
test-fast: $(STAMP)
	$(VENV)/bin/python -m pytest -q -n auto -m "not slow and not qemu and not rotorpy and not dask"

clean:
	rm -rf $(VENV) report
