"""Files in and out: inputs read with bounds, outputs written atomically.

An input is read only from a regular file of at most ``MAX_INPUT_BYTES``
(a FIFO, a device or a huge file is refused before reading). An output is
written beside its destination, then renamed onto it: an interrupted or failed
write leaves the previous file or nothing (not even the folders it created),
never half a file that looks valid.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

from .errors import InputError, OutputError

__all__ = ["MAX_INPUT_BYTES", "load_json", "read_input", "replacing", "write_json", "write_text"]

#: the largest URDF, gait, guess or parameter file read
MAX_INPUT_BYTES = 64 * 2**20


def read_input(path: str | Path, what: str, error: type[Exception] = InputError) -> str:
    """The UTF-8 text of the regular file ``path``; ``error`` naming ``what`` otherwise."""
    path = Path(path)
    try:
        info = path.stat()
    except OSError as exc:
        raise error(f"{what} {path}: cannot read ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{what} {path}: not a regular file (a folder, FIFO or device)")
    if info.st_size > MAX_INPUT_BYTES:
        raise error(f"{what} {path}: {info.st_size} bytes, over the {MAX_INPUT_BYTES} read")
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read(MAX_INPUT_BYTES + 1)
    except OSError as exc:
        raise error(f"{what} {path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise error(f"{what} {path}: not a UTF-8 text file") from None
    if len(text) > MAX_INPUT_BYTES:  # it grew since stat
        raise error(f"{what} {path}: over the {MAX_INPUT_BYTES} bytes read")
    return text


def load_json(text: str, where: str) -> Any:
    """``json.loads``, with malformed or absurdly nested documents as one InputError."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{where}: not JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise InputError(f"{where}: JSON nested too deeply") from None


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed onto it if the block ends without error.

    Parent folders are created; the file gets the usual permissions (umask).
    """
    path = Path(path)
    made = [p for p in (path.parent, *path.parent.parents) if not os.path.lexists(p)]
    tmp: Path | None = None
    done = False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        tmp = Path(name)
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private
        os.replace(tmp, path)
        done = True
    except OSError as exc:
        raise OutputError(path, exc.strerror or str(exc)) from None
    except OutputError as exc:  # writing the temporary file failed: name the destination
        if exc.path != tmp:
            raise
        raise OutputError(path, exc.reason) from None
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        if not done:
            for folder in made:  # nearest first: only the empty folders this write made
                with suppress(OSError):
                    folder.rmdir()


def write_text(path: str | Path, text: str) -> Path:
    """Write a text file atomically (see :func:`replacing`)."""
    with replacing(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | Path, doc: dict[str, Any]) -> Path:
    """Write a JSON document atomically; NaN is refused (ValueError)."""
    return write_text(path, json.dumps(doc, indent=1, allow_nan=False) + "\n")
