"""Files written whole or not at all: a temporary file in the same folder, then ``os.replace``.

A run killed while it saves (``SIGKILL``, a full disk, a second Ctrl-C) leaves the previous agent,
statistics, sidecar or ledger as they were, and at most a hidden ``.NAME.*.tmp`` beside them, never a
truncated file under the real name. ``os.replace`` is atomic on POSIX within one file system, which a
temporary file in the target's own folder guarantees. The temporary file is created with the mode a
plain ``open`` would give (0666 less the umask), so replaced files keep their usual permissions.
"""

from __future__ import annotations

import os
import secrets
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A fresh temporary path in ``path``'s folder to write to; when the block ends without an
    exception, the written file is synced and moved onto ``path``; otherwise it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    os.close(os.open(temporary, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    try:
        yield temporary
        with open(temporary, "rb+") as file:
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """``Path(path).write_text(text)``, atomically."""
    with replacing(path) as temporary:
        temporary.write_text(text)
    return Path(path)


def write_yaml(path: str | Path, data: Any) -> Path:
    """``data`` as YAML (keys in their order), atomically."""
    import yaml

    return write_text(path, yaml.safe_dump(data, sort_keys=False))


def copy(source: str | Path, target: str | Path) -> Path:
    """``shutil.copy2(source, target)``, atomically; ``target`` is a file path."""
    with replacing(target) as temporary:
        shutil.copy2(source, temporary)
    return Path(target)


def save_model(model: Any, path: str | Path) -> Path:
    """An SB3 (or SBX) model's ``save``, atomically; ``path`` is the ``.zip`` itself."""
    with replacing(path) as temporary:
        model.save(temporary)  # a suffix (.tmp) is there: SB3 adds no .zip
    return Path(path)


def save_vecnormalize(normalizer: Any, path: str | Path) -> Path:
    """``VecNormalize.save``, atomically."""
    with replacing(path) as temporary:
        normalizer.save(str(temporary))
    return Path(path)
