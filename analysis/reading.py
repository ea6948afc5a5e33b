"""A researcher's CSV, read strictly: size and row limits, ragged rows refused by line,
missing cells by name, every other cell kept as text for the column checks."""

from __future__ import annotations

import io
from pathlib import Path

import pandas as pd

from infantsim.errors import InfantsimError

MAX_DATA_BYTES = 16 * 2**20     # an infants' CSV: 16 MiB
MAX_DATA_ROWS = 200_000         # rows: a trial-level file of 10,000 infants x 20 trials
MISSING = ("", "NA")            # the cells that mean "no value"


def read_csv_strictly(path: Path, what: str = "data file") -> pd.DataFrame:
    """A user's CSV, read strictly: a regular UTF-8 file of at most MAX_DATA_BYTES and
    MAX_DATA_ROWS rows, every row as long as the header (a ragged row is refused naming
    its line), no column named twice. Lines starting with # are comments; the cells of
    MISSING are missing values, every other cell stays text (numbers are checked by
    column, so that `nan` or `inf` is refused rather than taken)."""
    import csv
    from infantsim.records import read_input
    path = Path(path)
    text = read_input(path, what, MAX_DATA_BYTES)
    header, rows, lines = None, [], []
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        for row in reader:
            line = reader.line_num
            if not row or row[0].lstrip().startswith("#"):
                continue                        # a blank or a comment line
            if header is None:
                header = [c.strip() for c in row]
                continue
            if len(row) != len(header):
                raise InfantsimError(f"{path}, line {line}: {len(row)} cells, but the header has "
                                     f"{len(header)}; give every row one cell per column")
            rows.append(row)
            lines.append(line)
            if len(rows) > MAX_DATA_ROWS:
                raise InfantsimError(f"{path} has more than {MAX_DATA_ROWS:,} rows; give at most "
                                     "that many (one row per infant or per trial)")
    except csv.Error as e:
        raise InfantsimError(f"{path} is not a readable CSV (line {reader.line_num}: {e})") from None
    if header is None:
        raise InfantsimError(f"{path} has no header and no rows; give one row per infant")
    seen = set()
    for c in header:
        if c in seen:
            raise InfantsimError(f"{path}: the column {c!r} appears twice in the header; name "
                                 "each column once")
        seen.add(c)
    df = pd.DataFrame(rows, columns=header, dtype=object)
    df = df.where(~df.isin(MISSING), None)
    df.index = pd.RangeIndex(len(df))
    df.attrs["lines"] = lines
    return df
