PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
DEMO_MECH ?= shaper

.PHONY: demo test install install-test lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip >/dev/null

# The stamp is touched after a successful install: `install` (and so `demo`) skips pip
# until pyproject.toml changes or the venv is made anew.
STAMP := $(VENV)/.installed

# `spherikin warm` compiles the numba kernels once (about a minute) and numba keeps them in
# its cache, so that no later command waits for them; where the cache is warm it only
# loads them (a second or two).
install: $(STAMP)
	@$(BIN)/spherikin warm

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -e ".[all]"
	@touch $(STAMP)

install-test: $(VENV)/.installed-test

$(VENV)/.installed-test: $(STAMP)
	$(BIN)/python -m pip install pytest hypothesis playwright ruff mypy
	@touch $@

demo: install
	@mkdir -p out
	$(BIN)/spherikin analyze $(DEMO_MECH)
	$(BIN)/spherikin plot $(DEMO_MECH) --view sphere --out out/$(DEMO_MECH)-sphere.png
	$(BIN)/spherikin plot $(DEMO_MECH) --view plane --out out/$(DEMO_MECH)-plane.png
	$(BIN)/spherikin sweep $(DEMO_MECH) --input A=-180:180:1 --out out/$(DEMO_MECH)-sweep.nc --no-progress >/dev/null
	$(BIN)/spherikin plot out/$(DEMO_MECH)-sweep.nc --out out/$(DEMO_MECH)-sweep.png
	$(BIN)/spherikin report $(DEMO_MECH) --out out/$(DEMO_MECH)-report.html
	@echo "figures: out/$(DEMO_MECH)-sphere.png, out/$(DEMO_MECH)-plane.png, out/$(DEMO_MECH)-sweep.png"
	@echo "sweep data: out/$(DEMO_MECH)-sweep.nc; report: out/$(DEMO_MECH)-report.html (open it in a browser, no network needed)"

test: install-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy -p spherikin
	$(BIN)/python -m pytest

lint: install-test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy -p spherikin

clean:
	rm -rf $(VENV) out build *.egg-info src/*.egg-info
