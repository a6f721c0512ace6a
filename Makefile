# Two commands on a fresh machine: `make run` (set up, open the viewer on the demo) and
# `make test` (set up, run the whole suite; the suite starts Xvfb itself when there is no display).
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
PYTHON ?= python3

.PHONY: install run test bench demo clean

install: $(STAMP)
	@bash scripts/apt-deps.sh

$(STAMP): pyproject.toml constraints.txt
	@bash scripts/apt-deps.sh
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -c constraints.txt -e ".[test]"
	@touch $(STAMP)

run: install
	$(PY) -m app $(ARGS)

test: install
	HOUGH_REQUIRE_GUI=1 $(PY) -m pytest $(ARGS)

bench: install
	$(PY) benchmarks/bench_vote.py

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
