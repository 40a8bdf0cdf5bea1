# The two commands of the README. Each bootstraps .venv from the pinned requirements.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
export OMP_NUM_THREADS := 1

.PHONY: test reproduce lint lab bench grade release clean-venv browser

$(STAMP): requirements.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -r requirements.txt
	$(BIN)/python -m pip install -q --no-deps --no-build-isolation -e .
	touch $(STAMP)

## make browser: Debian's chromium and chromium-driver for the viewer's browser test (as root; silent when present)
browser:
	@scripts/install_browser.sh

## make test: lint, then the whole test suite (notebooks included; the viewer in headless chromium),
## in PYTEST_WORKERS processes (pytest-xdist; default 2, one a core of the CI machine; 1: one process)
PYTEST_WORKERS ?= 2
test: $(STAMP) browser
	$(BIN)/ruff check ultra_lite tests scripts instructor
	MPLBACKEND=Agg $(BIN)/python -m pytest -q $(if $(filter 1,$(PYTEST_WORKERS)),,-n $(PYTEST_WORKERS))

## make reproduce: the quick profile of Table 1 (one seed, 256k + 256k frames a job; target at most 15 minutes on two cores: 5 min 42 s on a fresh clone at 1878fb4, 2026-12-18, the venv built and the feature and success caches filled from empty, the sweep itself 4 min 28 s)
reproduce: $(STAMP)
	MPLBACKEND=Agg $(BIN)/ultra-lite reproduce table1 --profile quick --seeds 1 --workers 2 --out runs/quick

lint: $(STAMP)
	$(BIN)/ruff check ultra_lite tests scripts instructor

## make lab: JupyterLab on 127.0.0.1 at the notebooks
lab: $(STAMP)
	$(BIN)/jupyter lab --ip=127.0.0.1 --no-browser --allow-root --notebook-dir=notebooks

## make release RELEASE=dir: the student release (nbgrader format, no solutions) into dir/course/
RELEASE ?= release
release: $(STAMP)
	$(BIN)/python scripts/notebooks.py release $(RELEASE)

## make grade SUBMISSIONS=dir: the hidden tests on every submitted notebook under dir -> grades.csv
SUBMISSIONS ?= submitted
GRADES ?= grades.csv
grade: $(STAMP)
	$(BIN)/python -m instructor grade $(SUBMISSIONS) --out $(GRADES)

bench: $(STAMP)
	$(BIN)/ultra-lite bench env
	$(BIN)/ultra-lite bench train

clean-venv:
	rm -rf $(VENV)
