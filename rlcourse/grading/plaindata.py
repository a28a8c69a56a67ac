"""Plain data across the process boundary: JSON plus numpy arrays, never pickle.

The student's kernel writes the results of a check's calls with :func:`dump`; the grader
reads them back with :func:`load`, which accepts only ``dict`` (string keys), ``list``,
``str``, ``int``, ``float``, ``bool``, ``None`` and numeric/bool/string numpy arrays. Nothing
the student controls is ever unpickled or called in the grader: an object with a custom
``__eq__`` or ``__float__`` has to become one of those types in the student's process.
"""

from __future__ import annotations

import io
import json
import math
import os
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["PlainDataError", "dump", "dumps", "load", "loads", "read_regular_file"]

_ARRAY_KEY = "__rlcourse_ndarray__"
_FLOAT_KEY = "__rlcourse_float__"
_ALLOWED_KINDS = set("biufcUS")  # bool, int, uint, float, complex, unicode, bytes
MAX_BYTES = 64 * 1024 * 1024  # results larger than this are refused


class PlainDataError(ValueError):
    """Data that is not plain (or too big) crossed the boundary."""


def _encode(value: Any, arrays: list[np.ndarray]) -> Any:
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if math.isfinite(value):
            return float(value)
        return {_FLOAT_KEY: repr(float(value))}  # nan / inf / -inf survive the round trip
    if isinstance(value, np.generic):
        return _encode(value.item(), arrays)
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in _ALLOWED_KINDS:
            raise PlainDataError(f"array of dtype {value.dtype} is not plain data")
        arrays.append(np.array(value, copy=True, order="C"))  # keeps 0-d arrays 0-d
        return {_ARRAY_KEY: len(arrays) - 1}
    if isinstance(value, dict):
        return {str(k): _encode(v, arrays) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_encode(v, arrays) for v in value]
    raise PlainDataError(f"{type(value).__name__} is not plain data")


def dumps(value: Any) -> bytes:
    """Serialise ``value`` (plain data only) to bytes: an ``.npz`` holding JSON and arrays."""
    arrays: list[np.ndarray] = []
    document = json.dumps(_encode(value, arrays), allow_nan=False)
    buffer = io.BytesIO()
    named = {f"a{i}": a for i, a in enumerate(arrays)}
    np.savez(buffer, __json__=np.array(document), **named)
    return buffer.getvalue()


def dump(value: Any, path: str | Path) -> None:
    """Write :func:`dumps` of ``value`` to ``path`` atomically (temp file, then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    tmp.write_bytes(dumps(value))
    tmp.replace(path)


def _decode(value: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(value, dict):
        if set(value) == {_ARRAY_KEY}:
            key = f"a{int(value[_ARRAY_KEY])}"
            if key not in arrays:
                raise PlainDataError(f"missing array {key}")
            return arrays[key]
        if set(value) == {_FLOAT_KEY}:
            text = str(value[_FLOAT_KEY])
            if text not in {"nan", "inf", "-inf"}:
                raise PlainDataError(f"bad float {text!r}")
            return float(text)
        return {str(k): _decode(v, arrays) for k, v in value.items()}
    if isinstance(value, list):
        return [_decode(v, arrays) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise PlainDataError(f"unexpected JSON value of type {type(value).__name__}")


def loads(data: bytes) -> Any:
    """Read bytes written by :func:`dumps`; refuses pickled objects and non-plain arrays."""
    if len(data) > MAX_BYTES:
        raise PlainDataError(f"result of {len(data)} bytes is larger than {MAX_BYTES}")
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            unpacked = sum(member.file_size for member in archive.infolist())
    except (zipfile.BadZipFile, ValueError) as exc:
        raise PlainDataError(f"not a plain-data archive: {exc}") from exc
    if unpacked > MAX_BYTES:
        raise PlainDataError(f"archive unpacks to {unpacked} bytes, more than {MAX_BYTES}")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except Exception as exc:  # a corrupt or forged file: zip, npy or pickle errors
        raise PlainDataError(f"not a plain-data archive: {exc}") from exc
    if "__json__" not in arrays:
        raise PlainDataError("archive has no JSON document")
    for name, array in arrays.items():
        if array.dtype.kind not in _ALLOWED_KINDS:
            raise PlainDataError(f"array {name} of dtype {array.dtype} is not plain data")
    try:
        document = json.loads(str(arrays.pop("__json__")))
    except ValueError as exc:
        raise PlainDataError(f"bad JSON document: {exc}") from exc
    return _decode(document, arrays)


def read_regular_file(path: str | Path, limit: int = MAX_BYTES) -> bytes:
    """The bytes of a regular file, at most ``limit`` of them, without following symlinks.

    Refuses FIFOs, devices and symlinks (reading a FIFO planted by a student's process would
    block the grader forever).
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise PlainDataError(f"{path} is not a regular file")
        if info.st_size > limit:
            raise PlainDataError(f"{path} is larger than {limit} bytes")
        with os.fdopen(fd, "rb", closefd=False) as f:
            return f.read(limit + 1)
    finally:
        os.close(fd)


def load(path: str | Path) -> Any:
    """Read a file written by :func:`dump` (a regular file, size-limited)."""
    try:
        data = read_regular_file(path)
    except OSError as exc:
        raise PlainDataError(f"cannot read {path}: {exc}") from exc
    return loads(data)
