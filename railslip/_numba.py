"""Single place where numba is imported, so the rest of the package reads plainly.

All kernels are compiled with ``cache=True``: the first run on a machine pays the
compilation (a few seconds), later runs load the cached machine code.
"""
from numba import njit as _njit


def kernel(func):
    """Compile ``func`` as a no-Python, cached, fastmath-free numba kernel."""
    return _njit(cache=True, fastmath=False, nogil=True)(func)
