"""The suite runs the compiled kernels with bounds checks.

Numba does not check indices by default: a kernel that reads or writes one element past an array
runs on, with whatever lies there. ``NUMBA_BOUNDSCHECK=1`` makes such an access raise
``IndexError``. Numba's cache does not tell checked from unchecked code, so the checked kernels are
cached apart from the package's own (``NUMBA_CACHE_DIR``), where no other process loads them.
Both must be set before numba is imported; subprocesses of the tests inherit them.
"""

import os
import tempfile
from pathlib import Path

os.environ.setdefault("NUMBA_BOUNDSCHECK", "1")
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(tempfile.gettempdir()) / "rollbot_gym-numba-boundscheck"))
