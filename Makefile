# Every target bootstraps .venv idempotently: the stamp is rebuilt only when pyproject.toml changes.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: serve test lint typecheck bench demo clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0 'numpy<2' mediapipe==0.10.21
	$(PY) -m pip install -q -e '.[test]'
	touch $(STAMP)

serve: $(STAMP)
	$(VENV)/bin/handretarget serve

# The demo writes its joints into a new temporary directory and prints where; DEMO_OUTPUT=FILE.npz puts them there.
demo: $(STAMP)
	$(VENV)/bin/handretarget demo $(if $(DEMO_OUTPUT),-o $(DEMO_OUTPUT))

# ruff, mypy (the typecheck target: an error fails the build), then two pytest workers (pytest-xdist): the suite is
# CPU-bound and CI has two cores; `pytest` alone runs serially.
test: $(STAMP)
	$(PY) -m ruff check app tests urdf fixtures bench examples
	$(MAKE) --no-print-directory typecheck
	$(PY) -m pytest -n 2

lint: $(STAMP)
	$(PY) -m ruff check app tests urdf fixtures bench examples

# mypy reads the package through a link named handretarget: the import name is mapped onto app/ (setup.py) by an
# editable install's import hook, which mypy cannot follow. The link lives in the ignored .venv/, so the target
# makes it on every run (absolute, so it holds wherever VENV points).
typecheck: $(STAMP)
	mkdir -p $(VENV)/typecheck && ln -sfn "$(CURDIR)/app" $(VENV)/typecheck/handretarget
	MYPYPATH=$(VENV)/typecheck $(PY) -m mypy -p handretarget

bench: $(STAMP)
	$(VENV)/bin/handretarget bench

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .mypy_cache
