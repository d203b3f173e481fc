"""The results table: one CSV file, one row per finished trial, appended as trials finish.

Each row is written whole and flushed (``os.fsync`` every few rows and at close), so an
interrupted study keeps every finished trial; a line torn by a kill (no newline at the end, or
too few fields) is dropped when the table is opened again. The header is the study's column
list: a table written by a different study (other parameters or metrics) is refused with a
clear error instead of being mixed. Floats are written with ``repr`` (exact round trip),
``inf`` for "did not settle within the run", empty for not applicable.
"""
import csv
import io
import math
import os
from pathlib import Path

import numpy as np


class TableError(ValueError):
    """The results file does not belong to this study or cannot be read."""


def _cell(v):
    if v is None:
        return ''
    if isinstance(v, (bool, np.bool_)):
        return 'true' if v else 'false'
    if isinstance(v, (float, np.floating)):
        return repr(float(v))          # exact round trip; numpy 2's repr would be 'np.float64(...)'
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return str(v)


def parse(value):
    """A cell back to Python: '' -> None, true/false -> bool, numbers -> float (inf kept)."""
    if value == '':
        return None
    if value in ('true', 'false'):
        return value == 'true'
    try:
        return float(value)
    except ValueError:
        return value


def read(path):
    """``(columns, rows)`` of a results file; rows as dicts of parsed values. Drops a torn
    last line (the file is not rewritten here)."""
    path = Path(path)
    with open(path, newline='', encoding='utf-8') as f:
        text = f.read()
    if not text:
        return [], []
    complete = text if text.endswith('\n') else text[:text.rfind('\n') + 1]
    reader = csv.reader(io.StringIO(complete))
    try:
        header = next(reader)
    except StopIteration:
        return [], []
    rows = []
    for fields in reader:
        if len(fields) != len(header):
            continue                                   # torn or foreign line
        row = {c: parse(v) for c, v in zip(header, fields)}
        for c in ('key', 'scenario', 'status', 'reason'):
            if c in row:
                row[c] = '' if row[c] is None else str(fields[header.index(c)])
        rows.append(row)
    return header, rows


class Table:
    """Append-only writer of one study's results; ``done`` maps key -> row already in the file."""

    FSYNC_EVERY = 20

    def __init__(self, path, columns, optional=()):
        """``optional``: trailing columns a table written before they existed may lack (they
        say where a trial ran, not what it gave)."""
        self.path = Path(path)
        self.columns = list(columns)
        self.done = {}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists() and self.path.stat().st_size > 0:
            header, rows = read(self.path)
            if header and header == [c for c in self.columns if c not in optional]:
                self.columns = header          # a table from before these columns: kept as it is
            if header and header != self.columns:
                missing = sorted(set(self.columns) - set(header))
                extra = sorted(set(header) - set(self.columns))
                raise TableError(
                    f'{self.path} holds results of a different study (columns differ: missing '
                    f'{missing}, extra {extra}); choose another --output or delete the file')
            self._truncate_torn_tail()
            self.done = {r['key']: r for r in rows}
            self._f = open(self.path, 'a', newline='', encoding='utf-8')
            if not header:
                self._write(self.columns)
        else:
            self._f = open(self.path, 'w', newline='', encoding='utf-8')
            self._write(self.columns)
        self._since_sync = 0

    def _truncate_torn_tail(self):
        with open(self.path, 'rb+') as f:
            data = f.read()
            if data and not data.endswith(b'\n'):
                f.truncate(data.rfind(b'\n') + 1)

    def _write(self, fields):
        buf = io.StringIO()
        csv.writer(buf, lineterminator='\n').writerow(fields)
        self._f.write(buf.getvalue())
        self._f.flush()

    def append(self, row):
        """Write one finished trial (a dict with every column)."""
        self._write([_cell(row.get(c)) for c in self.columns])
        self.done[row['key']] = row
        self._since_sync += 1
        if self._since_sync >= self.FSYNC_EVERY:
            os.fsync(self._f.fileno())
            self._since_sync = 0

    def close(self):
        if not self._f.closed:
            self._f.flush()
            os.fsync(self._f.fileno())
            self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def finite(v):
    return isinstance(v, float) and math.isfinite(v)
