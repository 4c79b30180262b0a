# python/python.mk -- the cffi package (python/), its virtual environment and its tests.
# Included by the top-level Makefile.
#
#   make venv          .venv with the pinned test dependencies and the axxb package built
#                      from python/ (which compiles src/*.c itself, -ffp-contract=off -O2)
#   make test-python   pytest tests/python in .venv (fails on any failure, and on no tests)
#   make typecheck     mypy on the package in .venv and on its documented usage (pytest
#                      runs the same: tests/python/test_typing_mypy.py)
#
# Needs only python3 (with venv/ensurepip, as pyenv's has) and, for the C sources, what
# `make deps` installs (liblapacke-dev). Debian's python3-* packages are not used.

PYTHON      ?= python3
AXXB_BACKEND ?= lapack
VENV        := .venv
VENV_PY     := $(VENV)/bin/python
VENV_PIP    := $(VENV_PY) -m pip --disable-pip-version-check -q
# Exact versions, all on PyPI for CPython 3.10-3.12 on x86-64 Linux (numpy 2.2, cffi 2.1 and
# mypy 2.4 need 3.10). setuptools and cffi are also the package's build requirements (the
# build below runs without isolation, in .venv); mypy is tests/python/test_typing_mypy.py's.
PY_PINS     := setuptools==80.9.0 cffi==2.1.1 numpy==2.2.6 pytest==8.4.2 \
               opencv-python-headless==4.12.0.88 mypy==2.4.1
PY_PKG_SRC  := python/pyproject.toml python/setup.py python/axxb_build.py \
               $(wildcard python/axxb/*.py python/axxb/*.pyi) python/axxb/py.typed \
               $(wildcard src/*.c src/*.h) include/axxb.h
PYTEST_ARGS ?=

.PHONY: venv test-python typecheck

# The package is built with the Makefile's least-squares back end (AXXB_BACKEND), so that
# it computes what build/axxb computes; the stamp names the back end it was built with.
PY_STAMP    := $(VENV)/.axxb-package-$(AXXB_BACKEND)

venv: $(PY_STAMP)

# The interpreter and the pinned dependencies; redone when the pins change.
$(VENV)/.axxb-deps: python/python.mk | deps
	test -x $(VENV_PY) || $(PYTHON) -m venv $(VENV)
	$(VENV_PIP) install $(PY_PINS)
	touch $@

# The package, rebuilt from a clean build folder whenever a Python or C source changes.
$(PY_STAMP): $(VENV)/.axxb-deps $(PY_PKG_SRC) | deps
	rm -rf python/build python/axxb.egg-info $(VENV)/.axxb-package-*
	AXXB_BACKEND=$(AXXB_BACKEND) $(VENV_PIP) install --no-deps --no-build-isolation \
	  --force-reinstall ./python
	$(VENV_PY) -c "import axxb; print('axxb', axxb.__version__, axxb.BACKEND, 'in $(VENV)')"
	touch $@

# pytest exits 5 when it collects no test: make fails then too. build/axxb (tools) is
# built first so that the Python/CLI bit-identity tests run rather than skip.
test-python: venv lib tools
	AXXB_BACKEND=$(AXXB_BACKEND) $(VENV_PY) -m pytest tests/python -q -p no:cacheprovider \
	  -rxXs $(PYTEST_ARGS)

# As a user's type checker sees the package (installed, py.typed), with the test's settings;
# the cache is kept in build/.
MYPY        := $(VENV_PY) -m mypy --config-file tests/python/mypy.ini --cache-dir $(BUILD)/mypy
typecheck: venv
	$(MYPY) -p axxb
	$(MYPY) tests/python/typing_usage.py
