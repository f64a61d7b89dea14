# Two entry points, each doing all the set-up it needs on a fresh machine (Python 3.11 + a C compiler):
#   make run    the paper's experiment: runs/paper_3module.mcap and its figures
#   make test   the whole test suite (two processes, in a random order: see README "Testing")
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-$(shell cat pyproject.toml | sha1sum | cut -c1-12)

.PHONY: run test codegen clean

run: $(STAMP)
	$(BIN)/vdcsim run scenarios/paper_3module.yaml -o runs/paper_3module.mcap
	$(BIN)/vdcsim plot runs/paper_3module.mcap

test: $(STAMP)
	$(BIN)/python -m pytest -n 2

codegen: $(STAMP)
	$(BIN)/vdcsim codegen

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	rm -f $(VENV)/.installed-* && touch $@

clean:
	rm -rf $(VENV) build *.egg-info
