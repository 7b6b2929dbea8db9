# The commands of the README: `make demo`, `make test`, `make tutorials`, `make docs`.
# Each creates the virtual environment on first use and installs the package.

VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
SCENARIO ?=

.PHONY: demo test lint bench-quick clean browser tutorials docs

$(STAMP): pyproject.toml
	@test -x $(PY) || { PYBIN=$$(sh tools/find_python.sh) && echo "creating $(VENV) with $$PYBIN" && $$PYBIN -m venv $(VENV); }
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --editable '.[test]'
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/drake-push demo $(SCENARIO) --html out/demo.html

browser:
	@sh tools/ensure_chromium.sh

# JupyterLab in the project's .venv, opened on tutorials/ (their outputs go to tutorials/out/, git-ignored).
# JUPYTER_ARGS: e.g. --no-browser --port 8890. As root (as on this project's machines) it adds --allow-root.
TUTORIALS_STAMP := $(VENV)/.tutorials-stamp
JUPYTER_ARGS ?=
$(TUTORIALS_STAMP): $(STAMP)
	$(PY) -m pip install --quiet --editable '.[test,tutorials]'
	@touch $(TUTORIALS_STAMP)

tutorials: $(TUTORIALS_STAMP)
	$(VENV)/bin/jupyter lab --notebook-dir=tutorials $$([ "$$(id -u)" = 0 ] && echo --allow-root) $(JUPYTER_ARGS)

# The API reference, generated from the docstrings by pdoc, into build/api/ (git-ignored).
docs: $(STAMP)
	$(PY) tools/build_api_docs.py build/api

test: $(STAMP) browser
	$(VENV)/bin/ruff check drake_push tests tools
	$(VENV)/bin/lint-imports
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check drake_push tests tools

clean:
	rm -rf out .pytest_cache build/api tutorials/out
