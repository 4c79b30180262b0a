# The compiled cffi module (axxb_build.py): the raw layer under the Pythonic API.
# ffi.cdef in axxb_build.py lists what lib holds (the public API of include/axxb.h).
from typing import Any

ffi: Any
lib: Any
