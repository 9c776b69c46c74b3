"""rhex: simulate, control and estimate the RHex hexapod robot.

Built from the master's thesis *Towards pronking with a hexapod robot*; modules
cite it by section, equation, table and figure number.
"""

import hashlib
import os
import shutil
from pathlib import Path

__version__ = "0.1.0"


def _numba_cache() -> None:
    """Where numba caches the compiled kernels (``NUMBA_CACHE_DIR``, unless set): a folder named after a hash of
    every source file that holds a kernel. numba checks only a kernel's own file, and misses a change of one it
    calls from another file (the runner's steps call the plant's and the sensors'); with the hash, an edit of
    any of them recompiles them all. Older folders are removed when a new one is made."""
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    package = Path(__file__).parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        source = path.read_bytes()
        if b"@njit" in source:
            digest.update(path.relative_to(package).as_posix().encode() + b"\0" + source)
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "rhex"
    folder = root / f"numba-{digest.hexdigest()[:16]}"
    if not folder.exists() and root.is_dir():
        for old in root.glob("numba-*"):
            shutil.rmtree(old, ignore_errors=True)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)


_numba_cache()
