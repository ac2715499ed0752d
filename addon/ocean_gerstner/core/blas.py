"""One BLAS thread around the lattice's matrix products (core.matrix_sum).

OpenBLAS threads a product itself; next to Blender's own threads, or on a loaded machine, its
threads wait for each other and a 5 ms frame takes 15-140 ms (measured on the 199-point
lattice). One thread is steady, and barely slower there. numpy has no public call for it, so
this finds the OpenBLAS that numpy's wheels bundle and calls its own thread setter; with
another BLAS (or none found) `controllable()` is False and the lattice keeps to FFTs.
"""

import contextlib
import ctypes
import functools
import glob
import os

import numpy as np


@functools.cache
def _openblas():
    """(get, set) of the thread count of numpy's bundled OpenBLAS, or None."""
    here = os.path.dirname(np.__file__)
    found = []
    for folder in (os.path.join(here, os.pardir, "numpy.libs"), os.path.join(here, ".dylibs")):
        found += sorted(glob.glob(os.path.join(folder, "*openblas*")))
    for path in found:
        try:
            lib = ctypes.CDLL(path)  # numpy's own copy: already loaded, the same library
        except OSError:
            continue
        # numpy 2's scipy-openblas prefixes its symbols; ILP64 builds suffix them
        for name in ("openblas{}64_", "openblas{}", "scipy_openblas{}64_", "scipy_openblas{}"):
            get = getattr(lib, name.format("_get_num_threads"), None)
            put = getattr(lib, name.format("_set_num_threads"), None)
            if get is not None and put is not None:
                get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                return get, put
    return None


def controllable():
    return _openblas() is not None


@contextlib.contextmanager
def one_thread():
    """BLAS on one thread inside the block, as many as before after it."""
    found = _openblas()
    if found is None:
        yield
        return
    get, put = found
    before = get()
    put(1)
    try:
        yield
    finally:
        put(before)
