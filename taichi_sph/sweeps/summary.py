"""A sweep's summary: one row per member (parameters, status, reason, metrics) as CSV and JSON,
and a plot of every metric against every varied parameter (finished members as dots, failed
ones as crosses along the bottom)."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from ..snapshots import atomic_write
from .member import FINISHED


def rows(results: list[dict], keys: list[str], metric_names: list[str]) -> list[dict]:
    """Flat rows in member order: member, status, reason, each parameter, each metric."""
    out = []
    for r in sorted(results, key=lambda r: r["member"]):
        row = {"member": r["member"], "status": r["status"], "reason": r.get("reason", "")}
        row.update({k: r["parameters"].get(k) for k in keys})
        row.update({m: (r.get("metrics") or {}).get(m) for m in metric_names})
        row["wall_time"] = r.get("wall_time")
        out.append(row)
    return out


def write_tables(folder: Path, table: list[dict], info: dict) -> tuple[Path, Path]:
    """``summary.csv`` and ``summary.json`` in ``folder``."""
    buffer = io.StringIO()
    if table:
        writer = csv.DictWriter(buffer, fieldnames=list(table[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in table)
    csv_path, json_path = folder / "summary.csv", folder / "summary.json"
    atomic_write(csv_path, lambda f: f.write(buffer.getvalue().encode()))
    text = json.dumps({**info, "members": table}, indent=2, default=_plain) + "\n"
    atomic_write(json_path, lambda f: f.write(text.encode()))
    return csv_path, json_path


def _plain(value):
    return None if isinstance(value, float) and not math.isfinite(value) else str(value)


def plot(folder: Path, table: list[dict], keys: list[str], metric_names: list[str]) -> Path:
    """``summary.png``: a grid of metric (rows) against parameter (columns)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_rows, n_cols = max(1, len(metric_names)), max(1, len(keys))
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(4.2 * n_cols, 3.0 * n_rows), squeeze=False)
    for i, metric in enumerate(metric_names):
        for j, key in enumerate(keys):
            ax = axes[i][j]
            good = [r for r in table if r["status"] == FINISHED and _finite(r[metric])]
            bad = [r for r in table if r["status"] != FINISHED]
            if good:
                pairs = sorted((r[key], r[metric]) for r in good if _numeric(r[key]))
                if pairs:
                    ax.plot([p[0] for p in pairs], [p[1] for p in pairs], "o-", ms=4)
            if bad and any(_numeric(r[key]) for r in bad):
                low = ax.get_ylim()[0]
                ax.plot(
                    [r[key] for r in bad if _numeric(r[key])],
                    [low] * sum(_numeric(r[key]) for r in bad),
                    "x",
                    color="crimson",
                    label="failed",
                )
                ax.legend(fontsize=8)
            ax.set_xlabel(key)
            ax.set_ylabel(metric.replace("_", " "))
            ax.grid(alpha=0.3)
    fig.tight_layout()
    path = folder / "summary.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _numeric(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _finite(value) -> bool:
    return _numeric(value) and math.isfinite(value)
