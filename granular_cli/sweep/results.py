"""The results file of a sweep: CSV appended case by case, so an interrupted sweep resumes.

Only the driving process writes; each row is flushed and fsynced as its case finishes.
A partial last line (the process was killed mid-write) is ignored when resuming.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

from ..errors import InputError, OutputError

__all__ = ["COLUMNS", "ResultsFile"]

COLUMNS = ("case_id", "pair", "engine", "chi", "theta_deg", "strain", "cells", "transformed",
           "order_parameter", "first_hard_touch_strain", "sigma_MPa", "wall_time_s", "converged", "error")


class ResultsFile:
    """``rows()``, ``done_ids()`` and ``append(row)`` on one CSV file."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.cut_off = False            # rows() found a partial last line
        if self.path.exists():
            header = self._read_text(first_line=True).strip()
            if header and tuple(header.split(",")) != COLUMNS:
                raise InputError(f"{str(self.path)!r} is not a granular sweep results file (its columns differ); "
                                 "give a CSV written by granular sweep, or a new file name for a new sweep")

    def _read_text(self, first_line: bool = False) -> str:
        """The file's text (or its first line), with one clear error for a folder, an unreadable
        or a binary file."""
        what = "give a CSV written by granular sweep, or a new file name for a new sweep"
        if self.path.is_dir():
            raise InputError(f"{str(self.path)!r} is a directory, not a granular sweep results file; {what}")
        try:
            # the header as before (newline=""); the whole text as read_text() reads it
            with open(self.path, newline="" if first_line else None, encoding="utf-8") as fh:
                return fh.readline() if first_line else fh.read()
        except UnicodeDecodeError:
            raise InputError(f"{str(self.path)!r} is not a granular sweep results file (not UTF-8 text); "
                             f"{what}") from None
        except OSError as exc:
            raise InputError(f"cannot read {str(self.path)!r}: {exc.strerror or exc.__class__.__name__}; "
                             f"{what}") from None

    def rows(self) -> list[dict]:
        """The complete rows.  A partial last line (a run killed mid-write) is left out and
        ``cut_off`` set — its case runs again, and the next append cuts it; any other row that
        does not have the file's columns makes the file a damaged one: InputError naming its line."""
        self.cut_off = False
        if not self.path.exists():
            return []
        text = self._read_text()
        if text and not text.endswith("\n"):  # killed mid-row: drop the partial line
            text = text[: text.rfind("\n") + 1]
            self.cut_off = True
        out = []
        reader = csv.reader(io.StringIO(text))
        for values in reader:
            if reader.line_num == 1 or not values:
                continue                                   # the header (checked on opening), a blank line
            if len(values) != len(COLUMNS):
                raise InputError(f"{str(self.path)!r} line {reader.line_num} has {len(values)} fields, not the "
                                 f"{len(COLUMNS)} of a granular sweep results file; it was left untouched — "
                                 "repair or remove that line, or give a new file name for a new sweep")
            r = dict(zip(COLUMNS, values))
            if r["case_id"]:
                out.append(r)
        return out

    def done_ids(self) -> set[str]:
        return {r["case_id"] for r in self.rows()}

    def append(self, row: dict) -> None:
        try:
            self._append(row)
        except OSError as exc:
            raise OutputError(f"cannot write {str(self.path)!r}: {exc.strerror or exc.__class__.__name__}") from None

    def _append(self, row: dict) -> None:
        new = not self.path.exists() or self.path.stat().st_size == 0
        if self.path.exists():
            # a partial last line from a killed run would merge with this row: cut it first
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):
                with open(self.path, "r+b") as fh:
                    fh.truncate(data.rfind(b"\n") + 1)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            if new:
                w.writerow(COLUMNS)
            w.writerow([_cell(row.get(c)) for c in COLUMNS])
            fh.flush()
            os.fsync(fh.fileno())


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, (dict, list, tuple)):
        return json.dumps(v)
    if isinstance(v, float):
        return repr(v)
    return v
