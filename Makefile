# Two entry points, each doing all the set-up it needs on a fresh machine (Python 3.11 + a C compiler):
#   make run    the paper's experiment: runs/paper_3module.mcap and its figures (installs what running needs)
#   make test   the whole test suite (adds the test packages and the microcontroller toolchains; two processes,
#               in a random order: see docs/testing.md)
#   make test-loaded   the same suite beside 8 busy processes (what it proves: docs/testing.md)
# Both install the exact versions of constraints.txt; pyproject.toml gives the ranges vdcsim works with.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
HASH := $(shell cat pyproject.toml constraints.txt | sha1sum | cut -c1-12)
RUN_STAMP := $(VENV)/.installed-run-$(HASH)
TEST_STAMP := $(VENV)/.installed-test-$(HASH)

.PHONY: run test test-loaded codegen clean embedded-toolchains

run: $(RUN_STAMP)
	$(BIN)/vdcsim run scenarios/paper_3module.yaml -o runs/paper_3module.mcap
	$(BIN)/vdcsim plot runs/paper_3module.mcap

test: $(TEST_STAMP) embedded-toolchains
	$(BIN)/python -m pytest -n 2

# the suite with the machine kept 4x oversubscribed: 8 busy processes beside the two test workers
test-loaded: $(TEST_STAMP) embedded-toolchains
	@pids=""; for i in 1 2 3 4 5 6 7 8; do (while :; do :; done) & pids="$$pids $$!"; done; \
	trap 'kill $$pids' EXIT INT TERM; $(BIN)/python -m pytest -n 2

# vdcsim embedded: Debian's cross compilers and picolibc for the Cortex-M and RV32 builds (as root, or with sudo)
EMBEDDED_PACKAGES := gcc-arm-none-eabi picolibc-arm-none-eabi gcc-riscv64-unknown-elf picolibc-riscv64-unknown-elf
embedded-toolchains:
	@if command -v arm-none-eabi-gcc >/dev/null && command -v riscv64-unknown-elf-gcc >/dev/null \
	    && [ -f /usr/lib/picolibc/arm-none-eabi/picolibc.specs ] && [ -f /usr/lib/picolibc/riscv64-unknown-elf/picolibc.specs ]; then \
	    true; \
	else \
	    SUDO=$$([ "$$(id -u)" = 0 ] || echo sudo); \
	    $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $(EMBEDDED_PACKAGES); \
	fi

codegen: $(RUN_STAMP)
	$(BIN)/vdcsim codegen

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(RUN_STAMP): pyproject.toml constraints.txt | $(VENV)/bin/python
	@echo "installing what running needs into $(VENV) (0.8 GB: a minute or more where nothing is cached)"
	$(BIN)/python -m pip install --progress-bar off -c constraints.txt -e .
	rm -f $(VENV)/.installed-run-* && touch $@

$(TEST_STAMP): pyproject.toml constraints.txt | $(VENV)/bin/python
	@echo "installing what running and testing need into $(VENV) (1.7 GB: minutes where nothing is cached)"
	$(BIN)/python -m pip install --progress-bar off -c constraints.txt -e '.[test]'
	rm -f $(VENV)/.installed-run-* $(VENV)/.installed-test-* && touch $(RUN_STAMP) $@

clean:
	rm -rf $(VENV) build *.egg-info
