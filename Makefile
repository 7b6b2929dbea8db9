# The two commands of the README: `make demo` and `make test`.
# Both create the virtual environment on first use and install the package.

VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
SCENARIO ?=

.PHONY: demo test lint bench-quick clean browser

$(STAMP): pyproject.toml
	@test -x $(PY) || { PYBIN=$$(sh tools/find_python.sh) && echo "creating $(VENV) with $$PYBIN" && $$PYBIN -m venv $(VENV); }
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --editable '.[test]'
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/drake-push demo $(SCENARIO) --html out/demo.html

browser:
	@sh tools/ensure_chromium.sh

test: $(STAMP) browser
	$(VENV)/bin/ruff check drake_push tests tools
	$(VENV)/bin/lint-imports
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check drake_push tests tools

clean:
	rm -rf out .pytest_cache
