"""Atomic writes: a temporary file beside the target, fsync, rename, so a crash or an error never
leaves a half-written or clobbered output; new files get the user's umask."""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

_UMASK = None


def _new_file_mode() -> int:
    global _UMASK
    if _UMASK is None:  # read once; os.umask can only be read by setting it
        _UMASK = os.umask(0o022)
        os.umask(_UMASK)
    return 0o666 & ~_UMASK


def atomic_write_bytes(path, data: bytes) -> int:
    """Write ``data`` to ``path`` atomically; return the number of bytes written.

    The bytes go to a temporary file in the same directory, are fsynced, and the file is
    renamed over ``path`` (``os.replace``). On any error the temporary file is removed and
    an existing ``path`` is left untouched. A replaced file keeps its permission bits.

    Raises
    ------
    FileNotFoundError
        The parent directory does not exist.
    IsADirectoryError
        ``path`` is a directory.
    """
    path = Path(path)
    parent = path.parent
    if not parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: the directory {parent} does not exist")
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a directory")
    mode = path.stat().st_mode & 0o7777 if path.exists() else _new_file_mode()
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    try:  # make the rename itself durable; not possible everywhere
        dfd = os.open(parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass
    return len(data)


def atomic_write_text(path, text: str, *, encoding: str = "utf-8") -> int:
    """:func:`atomic_write_bytes` of ``text`` encoded (newlines are written as given)."""
    return atomic_write_bytes(path, text.encode(encoding))


def atomic_write_npy(path, array) -> int:
    """Save ``array`` in ``.npy`` format to exactly ``path``, atomically."""
    buf = io.BytesIO()
    np.save(buf, np.asarray(array), allow_pickle=False)
    return atomic_write_bytes(path, buf.getvalue())
