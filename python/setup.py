"""setup.py exists for one reason: cffi's setuptools hook (cffi_modules). Metadata is in
pyproject.toml. The extension compiles ../src/*.c, so build from this folder in place
(pip does: `pip install ./python` from the repository root)."""
from setuptools import setup

setup(cffi_modules=["axxb_build.py:ffibuilder"])
