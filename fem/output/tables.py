"""Tables as CSV: one row per record, floats to 10 significant digits, None as empty."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


def cell(v: Any) -> Any:
    """A CSV cell: '' for None, a float to 10 significant digits, anything else as it is."""
    return "" if v is None else (f"{v:.10g}" if isinstance(v, float) else v)


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    """``rows`` (mappings) as CSV with a header of ``columns`` (missing keys: empty)."""
    with Path(path).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([cell(r.get(c)) for c in columns])
