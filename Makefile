# rankorder: every target sets itself up from a fresh clone.
PY      ?= $(shell command -v python3.10 || echo python3)
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
export PIP_NO_CACHE_DIR := 1
export PIP_DISABLE_PIP_VERSION_CHECK := 1
export MPLCONFIGDIR := $(CURDIR)/.cache/matplotlib
export PYTHONDONTWRITEBYTECODE := 1
# The tbp.monty environment (docs/monty.md): Python 3.11, from pyenv/PATH or Debian's python3.11.
PY311   ?= $(shell command -v python3.11 || echo /usr/bin/python3.11)
MVENV   := .venv-monty
MSTAMP  := $(MVENV)/.installed

# The foreign NIR consumer snntorch (docs/deploy.md): torch's CPU wheel here is cp311, so its own Python 3.11 venv.
NVENV   := .venv-nir
NSTAMP  := $(NVENV)/.installed

# A Python 3.11 venv $(1) installed --no-deps from the frozen list $(2) (apt's python3.11 where it is missing).
define py311_venv
	@test -x $(PY311) || command -v $(PY311) >/dev/null || { apt-get update -q && apt-get install -y -q python3.11 python3.11-venv; }
	@test -x $(1)/bin/python || $(PY311) -m venv $(1) || { rm -rf $(1); \
	  apt-get update -q && apt-get install -y -q python3.11-venv && $(PY311) -m venv $(1); }
	$(1)/bin/python -m pip install -q --no-deps -r $(2)
	@touch $(1)/.installed
endef

.PHONY: demo test test-all install clean benchmarks monty browser

$(STAMP): pyproject.toml constraints.txt
	@test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[test,profile]'
	@touch $(STAMP)

$(NSTAMP): constraints-nir.txt
	$(call py311_venv,$(NVENV),constraints-nir.txt)

install: $(STAMP) $(NSTAMP)

$(MSTAMP): constraints-monty.txt
	$(call py311_venv,$(MVENV),constraints-monty.txt)

monty: $(MSTAMP)

# headless Chromium for tests/reports/test_report_html.py: Debian's chromium-headless-shell
browser:
	@command -v chromium-headless-shell >/dev/null || command -v chromium >/dev/null || { \
	  apt-get update -q && apt-get install -y -q --no-install-recommends chromium-headless-shell; }

demo: $(STAMP)
	$(BIN)/rankorder reproduce --out results

test: $(STAMP) $(MSTAMP) $(NSTAMP) browser
	$(BIN)/python -m pytest -q -n 2
	$(MVENV)/bin/python -m pytest -q -p no:cacheprovider tests/monty

test-all: $(STAMP) $(MSTAMP) $(NSTAMP) browser
	$(BIN)/python -m pytest -q -n 2 -m ''
	$(MVENV)/bin/python -m pytest -q -p no:cacheprovider -m '' tests/monty

benchmarks: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) $(MVENV) $(NVENV) .cache results
