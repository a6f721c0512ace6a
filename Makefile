# Two commands on a fresh machine: `make run` (set up, open the viewer on the demo) and
# `make test` (set up, lint, run the whole suite; the suite starts Xvfb itself when there is no display).
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
PYTHON ?= python3

.PHONY: install run test test-fast lint format bench demo clean

# the bytecode of our own modules, as pip writes it for a non-editable install: an editable one
# has none, and where PYTHONDONTWRITEBYTECODE is set every run compiled each module it imports (0.25 s of
# CPU of a 1.9 s simplify on sphere.obj); a module edited since is compiled again here
install: $(STAMP)
	@bash scripts/apt-deps.sh
	@$(PY) -m compileall -q houghcore app >/dev/null

$(STAMP): pyproject.toml constraints.txt
	@bash scripts/apt-deps.sh
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -c constraints.txt -e ".[gui,plot,lint,test]"
	@touch $(STAMP)

run: install
	$(PY) -m app $(ARGS)

# the suite on every core (pytest-xdist), a test module to a worker: a module's fixtures (the
# decoded grid, the hostile corpus's CLI runs) are made once; WORKERS=0 runs it in one process
WORKERS ?= auto
test: lint
	HOUGH_REQUIRE_GUI=1 $(PY) -m pytest -n $(WORKERS) --dist loadscope $(ARGS)

# the quick pass: the same set-up, the suite without the tests marked slow (about 1.5 s or more on
# an idle core, and the CLI, the viewer or pip in a subprocess); `make test` runs them too
test-fast: lint
	HOUGH_REQUIRE_GUI=1 $(PY) -m pytest -n $(WORKERS) --dist loadscope -m "not slow" $(ARGS)

# ruff (lint and format, configured in pyproject.toml) and mypy on houghcore and app (files in pyproject.toml)
lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

format: install
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

bench: install
	$(PY) benchmarks/bench_vote.py

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
