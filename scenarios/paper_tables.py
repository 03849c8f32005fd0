"""The paper's Tables 1 and 2 (``shared/reference/paper_tables.csv``), bundled with the package."""
from __future__ import annotations

import csv
import os
from dataclasses import dataclass

import numpy as np

_PATH = os.path.join(os.path.dirname(__file__), "data", "paper_tables.csv")
COLUMNS = ("exact", "ff3", "pf3", "aug3", "ff5", "pf5", "aug5")


@dataclass(frozen=True)
class PaperTable:
    """One of the paper's tables: theta2 (deg) and each column's printed frequencies (rad/s).

    A missing cell (a model with fewer modes than the row) is NaN.
    """

    number: int
    theta2_deg: float
    columns: dict

    def column(self, name: str) -> np.ndarray:
        return self.columns[name]


def load_tables(path: str = _PATH) -> dict:
    """Tables keyed by number (1: theta2 = 0, 2: theta2 = 90 deg)."""
    rows = {}
    with open(path) as fh:
        for r in csv.DictReader(line for line in fh if not line.startswith("#")):
            rows.setdefault(int(r["table"]), []).append(r)
    out = {}
    for num, rs in rows.items():
        rs.sort(key=lambda r: int(r["row"]))
        cols = {c: np.array([float(r[c]) if r[c] else np.nan for r in rs]) for c in COLUMNS}
        out[num] = PaperTable(number=num, theta2_deg=float(rs[0]["theta2_deg"]), columns=cols)
    return out
