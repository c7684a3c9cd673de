"""numba's disk cache of a kernel that compiles in kernels of other files: dropped when any of them changes.

numba keys a cached function on its own file only. A kernel that calls compiled kernels of other
modules (the coupled frame, the periodic propagator) would keep their old arithmetic after an
edit of theirs. :func:`drop_stale_cache` keeps a SHA-256 digest of every source such a kernel
compiles in beside its cache and flushes the cache when the digest differs.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

__all__ = ["drop_stale_cache", "sources_digest"]


def sources_digest(files: Iterable[Path], root: Path) -> str:
    """SHA-256 of the files' paths (relative to `root`) and contents, in the order given."""
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(Path(path).resolve().relative_to(root)).encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


def drop_stale_cache(dispatcher, stamp_name: str, digest: str) -> None:
    """Flush `dispatcher`'s numba cache unless the stamp `stamp_name` beside it holds `digest`; then stamp it.

    Parameters
    ----------
    dispatcher : numba dispatcher
        A ``numba.njit(cache=True)`` function.
    stamp_name : str
        File name of the stamp in the dispatcher's cache folder.
    digest : str
        :func:`sources_digest` of what it compiles in.
    """
    cache = getattr(dispatcher, "_cache", None)
    path = getattr(cache, "_cache_path", None)
    if path is None:
        return
    stamp = Path(path) / stamp_name
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    cache.flush()
    try:
        stamp.write_text(digest)
    except OSError:
        pass
