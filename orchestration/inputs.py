"""Reading the files users hand the project (system files, sweep specs, a sweep folder's spec.json and case
files, a run folder's run.json): one place that turns every way such a file can be unreadable into one
:class:`InputFileError` naming the file and what is wrong with it, never a traceback.

The ways are: it cannot be opened (missing, a folder, no permission, an I/O error), it is not UTF-8, it is not
TOML or JSON, it is nested deeper than the parser can follow (Python's parsers recurse: a file nested a few
thousand levels deep ends in a RecursionError), or its top level is not a table where one is needed.
"""

from __future__ import annotations

import contextlib
import json
import tomllib
from pathlib import Path
from typing import Any


class InputFileError(ValueError):
    """A file that cannot be read as what it should be; the message names the file and the cause."""


@contextlib.contextmanager
def reading(path: Path, what: str):
    """Turn the errors of opening and decoding ``path`` inside the block into :class:`InputFileError` naming it
    (what the block raises otherwise passes through)."""
    try:
        yield
    except IsADirectoryError:
        raise InputFileError(f"{path}: {what} is a folder, not a file") from None
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such {what}") from None
    except OSError as exc:
        raise InputFileError(f"{path}: {what} cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise InputFileError(f"{path}: not a text file (a {what} is UTF-8 text; byte {exc.start}: {exc.reason})") \
            from None


def _text(path: Path, what: str) -> str:
    with reading(path, what):
        return path.read_text(encoding="utf-8-sig")  # a UTF-8 BOM (some editors write one) is no error


def _parsed(parse, text: str, path: Path, what: str, kind: str) -> Any:
    try:
        return parse(text)
    except RecursionError:
        raise InputFileError(f"{path}: {what} is nested too deeply to be read as {kind}") from None
    except ValueError as exc:  # (TOMLDecodeError and JSONDecodeError are ValueErrors)
        raise InputFileError(f"{path}: {what} is not valid {kind}: {exc}") from None


def _table(data: Any, path: Path, what: str, kind: str) -> dict:
    if not isinstance(data, dict):
        raise InputFileError(f"{path}: {what} holds a {kind} {type(data).__name__}, not a table of keys")
    return data


def read_toml(path: Path | str, what: str = "file") -> dict:
    """The table of the TOML file ``path`` (``what`` names it in messages: "system file", "sweep spec")."""
    path = Path(path)
    return _parsed(tomllib.loads, _text(path, what), path, what, "TOML")


def read_json(path: Path | str, what: str = "file", table: bool = True) -> Any:
    """The JSON document of ``path``; with ``table``, it must be an object (a dict)."""
    path = Path(path)
    data = _parsed(json.loads, _text(path, what), path, what, "JSON")
    return _table(data, path, what, "JSON") if table else data
