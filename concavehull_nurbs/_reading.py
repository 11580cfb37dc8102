"""Reading input files safely: strict JSON (duplicate keys, non-finite and overflowing numbers
refused), regular files only, a size limit enforced while reading, references confined to the
scene's folder, and the field checks shared by surface and curve scenes."""
from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

from ._files import atomic_write_text
from .errors import InvalidInputError


MAX_FILE_BYTES = 256 * 1024 * 1024
SCENE_VERSION = 1


# ---------------------------------------------------------------------------- strict JSON
class _NonFinite:
    """Placeholder the parser puts where a NaN or infinite number was written."""

    def __init__(self, token: str, overflow: bool = False) -> None:
        self.token = token
        self.overflow = overflow


class _DupDict(dict):
    """A JSON object in which a key was repeated."""

    duplicate: str = ""


def _parse_float(text: str) -> Any:
    value = float(text)
    if np.isfinite(value):
        return value
    overflow = text.strip("+-").lower() not in ("inf", "infinity", "nan")
    return _NonFinite(text if len(text) <= 24 else text[:12] + "...", overflow)


def _parse_int(text: str) -> Any:
    """An integer that fits a float (every coordinate becomes one), else a placeholder."""
    if len(text) > 320:  # beyond 1.8e308 whatever the digits; never convert a huge string
        return _NonFinite(text[:12] + "...", True)
    value = int(text)
    try:
        float(value)
    except OverflowError:
        return _NonFinite(text[:12] + "...", True)
    return value


def _pairs(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            dup = _DupDict(out)
            dup.duplicate = key
            out = dup
        out[key] = value
    return out


def _find_defect(value: Any, where: str) -> tuple[str, str] | None:
    """Locate the first non-finite number or duplicate key: ``(where, message)``."""
    if isinstance(value, _NonFinite):
        if value.overflow:
            return where, (
                f"{where or 'a value'} is {value.token}, too large for a floating-point number "
                "(above 1.8e308); every number must be finite"
            )
        return where, f"{where or 'a value'} is {value.token}; every number must be finite"
    if isinstance(value, dict):
        if isinstance(value, _DupDict):
            return where, f"field {value.duplicate!r} is given twice{' in ' + where if where else ''}"
        for k, v in value.items():
            found = _find_defect(v, f"{where}.{k}" if where else str(k))
            if found:
                return found
    elif isinstance(value, list):
        for i, v in enumerate(value):
            found = _find_defect(v, f"{where}[{i}]")
            if found:
                return found
    return None


def _read_json(path: Path, source: str) -> Any:
    """Read a JSON document strictly; raise InvalidInputError on any defect."""
    data = _read_bytes(path, source)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InvalidInputError(f"not a UTF-8 text file (bad byte at offset {err.start})", source=source) from err
    if not text.strip():
        raise InvalidInputError("the file is empty", source=source)
    try:
        return json.loads(
            text,
            parse_constant=lambda tok: _NonFinite(tok),
            parse_float=_parse_float,
            parse_int=_parse_int,
            object_pairs_hook=_pairs,
        )
    except json.JSONDecodeError as err:
        raise InvalidInputError(
            f"not valid JSON: {err.msg} at line {err.lineno}, column {err.colno}", source=source
        ) from err
    except RecursionError as err:
        raise InvalidInputError("not usable JSON: the document is nested too deeply", source=source) from err


def _open_regular(path: Path, source: str) -> int:
    """Open ``path`` for reading if it is a regular file: a file descriptor (the caller closes it).

    The file is opened non-blocking and checked with ``fstat`` on the open descriptor, so a FIFO
    never blocks and the check is about the very file that would be read.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise InvalidInputError("file not found", source=source) from None
    except IsADirectoryError:
        raise InvalidInputError("is a directory, not a file", source=source) from None
    except OSError as err:
        raise InvalidInputError(f"cannot read the file ({err.strerror or err})", source=source) from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise InvalidInputError("is a directory, not a file", source=source)
        if not stat.S_ISREG(mode):
            kind = "a FIFO" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else (
                "a socket" if stat.S_ISSOCK(mode) else "a special file")
            raise InvalidInputError(f"is {kind}, not a regular file; only regular files are read", source=source)
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    return fd


def _too_large(source: str) -> InvalidInputError:
    return InvalidInputError(f"the file is too large (the limit is {MAX_FILE_BYTES} bytes)", source=source)


def _check_readable(path: Path, source: str) -> None:
    """Raise unless ``path`` is a readable regular file within the size limit (reads nothing)."""
    fd = _open_regular(path, source)
    try:
        if os.fstat(fd).st_size > MAX_FILE_BYTES:
            raise _too_large(source)
    finally:
        os.close(fd)


def _read_bytes(path: Path, source: str) -> bytes:
    """The bytes of a regular file, at most :data:`MAX_FILE_BYTES` (counted while reading)."""
    fd = _open_regular(path, source)
    try:
        if os.fstat(fd).st_size > MAX_FILE_BYTES:
            raise _too_large(source)
        chunks: list[bytes] = []
        total = 0
        while True:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                break
            total += len(chunk)
            if total > MAX_FILE_BYTES:
                raise _too_large(source)
            chunks.append(chunk)
        return b"".join(chunks)
    except OSError as err:
        raise InvalidInputError(f"cannot read the file ({err.strerror or err})", source=source) from None
    finally:
        os.close(fd)


def _reference(ref: str, base: Path, allow_outside: bool) -> Path:
    """The path a scene's ``file`` field names, confined to the scene's folder ``base``.

    A refusal says nothing of the target (not its content, not whether it exists).
    """
    target = Path(ref) if os.path.isabs(ref) else base / ref
    if allow_outside:
        return target
    hint = "; a trusted scene may be loaded with --allow-outside-references (allow_outside=True)"
    if os.path.isabs(ref):
        raise InvalidInputError("the referenced file is an absolute path; references must stay inside the scene's folder" + hint)
    try:
        inside = target.resolve().is_relative_to(base.resolve())
    except (OSError, RuntimeError, ValueError):  # a symlink loop or an unusable name
        inside = False
    if not inside:
        raise InvalidInputError("the referenced file lies outside the scene's folder; references must stay inside it" + hint)
    return target


# ---------------------------------------------------------------------------- field checks
def _show(value: Any) -> str:
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number(v: Any, key: str) -> float:
    if not _is_number(v):
        raise InvalidInputError(f"{key} must be a number, got {_show(v)}")
    return float(v)


def _integer(v: Any, key: str) -> int:
    if isinstance(v, float) and v.is_integer():
        return int(v)
    if not isinstance(v, int) or isinstance(v, bool):
        raise InvalidInputError(f"{key} must be a whole number, got {_show(v)}")
    return v


def _numbers(v: Any, key: str, length: int | None = None, what: str = "numbers") -> list[float]:
    if not isinstance(v, list) or not all(_is_number(x) for x in v):
        n = f"{length} " if length else ""
        raise InvalidInputError(f"{key} must be a list of {n}{what}, got {_show(v)}")
    if length is not None and len(v) != length:
        raise InvalidInputError(f"{key} must be a list of {length} {what}, got {len(v)} values: {_show(v)}")
    return [float(x) for x in v]


def _vec3(v: Any, key: str) -> list[float]:
    return _numbers(v, key, 3, "numbers [x, y, z]")


def _matrix3(v: Any, key: str) -> list[list[float]]:
    if isinstance(v, list) and len(v) == 9 and all(_is_number(x) for x in v):
        return [[float(x) for x in v[3 * i : 3 * i + 3]] for i in range(3)]
    if not isinstance(v, list) or len(v) != 3:
        raise InvalidInputError(f"{key} must be a 3x3 matrix (three rows of three numbers), got {_show(v)}")
    return [_numbers(row, f"{key} row {i}", 3) for i, row in enumerate(v)]


def _points2(v: Any, key: str) -> list[list[float]]:
    if not isinstance(v, list) or not v:
        raise InvalidInputError(f"{key} must be a non-empty list of [r, z] points, got {_show(v)}")
    return [_numbers(p, f"{key}[{i}]", 2, "numbers [r, z]") for i, p in enumerate(v)]


#: fields every scene entry may have besides its type's own
COMMON_FIELDS = ("type", "name", "description")


def checked_entry(entry: Any, types: dict[str, tuple[tuple[str, ...], tuple[str, ...]]], *, what: str,
                  unknown: str) -> str:
    """The type of a scene entry after the checks every entry gets: a JSON object without
    non-finite numbers, a known ``type``, no unknown and no missing fields, string names.

    Parameters
    ----------
    entry : Any
        The parsed entry.
    types : dict
        ``type -> (required fields, optional fields)``.
    what : str
        The entries' noun in messages ("surface", "curve").
    unknown : str
        The words before an unknown type in its message ("unknown type").

    Raises
    ------
    InvalidInputError
        Naming the defect (the caller adds the entry's index and file).
    """
    if not isinstance(entry, dict):
        raise InvalidInputError(f'each {what} must be a JSON object with a "type", got {_show(entry)}')
    found = _find_defect(entry, "")
    if found:
        raise InvalidInputError(found[1])
    kind = entry.get("type")
    known = ", ".join(types)
    if kind is None:
        raise InvalidInputError(f'missing field "type" (one of {known})')
    if not isinstance(kind, str) or kind not in types:
        raise InvalidInputError(f"{unknown} {_show(kind)}; expected one of {known}")
    required, optional = types[kind]
    extra = sorted(set(entry) - set(required) - set(optional) - set(COMMON_FIELDS))
    if extra:
        fields = ", ".join(sorted(set(required) | set(optional)) + ["name", "description"])
        raise InvalidInputError(f"unknown field {extra[0]!r} for a {kind} (allowed: {fields})")
    missing = [k for k in required if k not in entry]
    if missing:
        raise InvalidInputError(f"a {kind} needs {', '.join(required)}; missing {', '.join(missing)}")
    for key in ("name", "description"):
        if key in entry and not isinstance(entry[key], str):
            raise InvalidInputError(f"{key} must be a string, got {_show(entry[key])}")
    return kind


def write_scene(path: Path, key: str, entries: list[dict]) -> Path:
    """Write ``{"version": SCENE_VERSION, key: entries}`` to ``path`` atomically.

    Raises
    ------
    InvalidInputError
        When ``entries`` is empty or holds a non-finite number (nothing is written).
    """
    what = key[:-1]  # "surfaces" -> "surface", "curves" -> "curve"
    if not entries:
        raise InvalidInputError(f"save_scene needs at least one {what}")
    try:
        text = json.dumps({"version": SCENE_VERSION, key: entries}, indent=1, allow_nan=False)
    except ValueError as err:
        raise InvalidInputError(f"a {what} holds a non-finite number ({err})", source=str(path)) from err
    atomic_write_text(path, text + "\n")
    return path
