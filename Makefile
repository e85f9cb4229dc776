# Two commands do all set-up on a fresh machine with Python 3.11:
#   make reproduce   the paper reproduction on the default scenario -> results/reproduce
#   make test        the test suite
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
OUT    ?= results/reproduce

.PHONY: test reproduce robustness gallery install browser graphviz docs benchmark clean

# The install ends by compiling the reproduction's Numba kernels into their on-disk cache
# (reproduction.warm_up: 35-40 s on an empty cache, 6 s warm), so the first `make reproduce` does not.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	$(PY) -c "from stewart_fapc.studies.reproduction import warm_up; warm_up()"
	touch $(STAMP)

install: $(STAMP)

# The docs extra (Sphinx, furo, myst-nb, sphinx-click) on top of the test extra.
DOCS_STAMP := $(VENV)/.docs-installed-stamp
$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(PY) -m pip install --quiet -e ".[test,docs]"
	touch $(DOCS_STAMP)

# Two pytest-xdist workers (the suite's budget is 10 min on 2 cores); worksteal hands each
# worker a contiguous half of the tests (module fixtures mostly run once) and balances the end.
test: $(STAMP) browser
	$(PY) -m pytest -q -n 2 --dist worksteal

reproduce: $(STAMP)
	$(VENV)/bin/stewart-fapc reproduce --animation --out $(OUT)

# The robustness study (the shipped robustness.yaml): `make robustness` (580 runs, minutes) or
# `make robustness QUICK=1` (280 runs, the 10 s points and the references); resumable, regenerates robustness.md from the runs.
ROBUSTNESS_OUT ?= results/robustness
robustness: $(STAMP)
	$(VENV)/bin/stewart-fapc robustness $(if $(QUICK),--quick) --out $(ROBUSTNESS_OUT)

# Refresh the docs' gallery and tables (docs/figures, docs/claims*.md, docs/ablation.csv) from a finished `make reproduce`.
GALLERY := fig11_12_reference fig13_14_conventional_smc fig15_16_fapc_rpc_errors \
           fig17_18_fapc_rpc_estimate_errors fig21_perturbation_vs_estimate fig28_control_input
gallery:
	mkdir -p docs/figures
	for f in $(GALLERY); do cp $(OUT)/$$f.png docs/figures/; done
	cp $(OUT)/claims.md docs/claims.md
	cp $(OUT)/claims_summary.md docs/claims_summary.md
	cp $(OUT)/ablation.csv docs/ablation.csv

# Headless Chromium for tests/views/test_animation.py (Debian's package), installed when missing.
# Needs root; otherwise it says so and that test skips (under CI it fails instead).
browser:
	@if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; \
	else echo "note: chromium is missing and this is not root: the browser test will skip"; fi

# Graphviz's `dot` (Debian's package) draws the closed-loop diagram of docs/architecture.md.
graphviz:
	@if command -v dot >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz; \
	else echo "note: graphviz (dot) is missing and this is not root: the docs build will fail" >&2; fi

# The documentation: Sphinx, offline, warnings as errors, nitpicky -> docs/_build/html.
# Executes the notebooks (cached in docs/_build/.jupyter_cache-*): NOTEBOOKS=short (default)
# in their short test mode, NOTEBOOKS=full as a reader runs them. Then a headless Chromium
# opens the built index and one API page (docs/_tests/test_site.py).
DOCS_OUT ?= docs/_build/html
NOTEBOOKS ?= short
docs: $(DOCS_STAMP) graphviz browser
	NOTEBOOKS=$(NOTEBOOKS) $(PY) -m sphinx -b html -E -W --keep-going -n -q docs $(DOCS_OUT)
	$(PY) -m pytest -q -p no:cacheprovider docs/_tests

# Every benchmark, each writing its figures to docs/benchmarks/<name>.json (the docs'
# "Speed" figures); a quiet machine gives steadier wall-clock ratios. Tens of minutes.
benchmark: $(STAMP)
	mkdir -p docs/benchmarks
	for script in benchmarks/*.py; do \
	  $(PY) $$script --json docs/benchmarks/$$(basename $$script .py).json || exit 1; done

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache docs/_build docs/_generated docs/api/[!i]*.md
