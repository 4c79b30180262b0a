# The Python package (cffi). Targets: venv, test-python.
.PHONY: venv test-python
test-python:
