# Two entry points, each doing all the set-up it needs on a fresh machine (Python 3.11 + a C compiler):
#   make run    the paper's experiment: runs/paper_3module.mcap and its figures (installs what running needs)
#   make test   the whole test suite (adds the test packages; two processes, in a random order: see README "Testing")
# Both install the exact versions of constraints.txt; pyproject.toml gives the ranges vdcsim works with.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
HASH := $(shell cat pyproject.toml constraints.txt | sha1sum | cut -c1-12)
RUN_STAMP := $(VENV)/.installed-run-$(HASH)
TEST_STAMP := $(VENV)/.installed-test-$(HASH)

.PHONY: run test codegen clean

run: $(RUN_STAMP)
	$(BIN)/vdcsim run scenarios/paper_3module.yaml -o runs/paper_3module.mcap
	$(BIN)/vdcsim plot runs/paper_3module.mcap

test: $(TEST_STAMP)
	$(BIN)/python -m pytest -n 2

codegen: $(RUN_STAMP)
	$(BIN)/vdcsim codegen

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(RUN_STAMP): pyproject.toml constraints.txt | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet -c constraints.txt -e .
	rm -f $(VENV)/.installed-run-* && touch $@

$(TEST_STAMP): pyproject.toml constraints.txt | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	rm -f $(VENV)/.installed-run-* $(VENV)/.installed-test-* && touch $(RUN_STAMP) $@

clean:
	rm -rf $(VENV) build *.egg-info
