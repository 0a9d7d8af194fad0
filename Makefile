# The two commands of the README.  Each sets up its own virtual environment (.venv) first.
#   make run   - the main job on the shipped default scenario (generate, verify, simulate) -> report/
#   make test  - the test suite (the setup installs the extras the tests need: test, rotorpy)
PYTHON ?= python3
VENV   := .venv
STAMP  := $(VENV)/.installed

.PHONY: run test setup clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e '.[test,rotorpy,campaign]'
	touch $(STAMP)

setup: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/fxtsym run --out report

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q

clean:
	rm -rf $(VENV) report
