"""A sweep's summary: one row per member (parameters, status, reason, metrics, the node that
ran it, its wall time) as CSV and JSON, and a plot of every metric against every varied
parameter (finished members as dots, failed ones as crosses along the bottom)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from ...outputs.jsonio import atomic_write, write_json
from .member import FINISHED

PANELS_PER_ROW = 3
"""Panels in a row of the summary plot of a one-parameter sweep."""
LOG_AXIS_SPAN = 20.0
"""A parameter whose largest value exceeds its smallest this many times is drawn on a log axis."""


def rows(results: list[dict], keys: list[str], metric_names: list[str]) -> list[dict]:
    """Flat rows in member order: member, status, reason, each parameter, each metric."""
    out = []
    for r in sorted(results, key=lambda r: r["member"]):
        row = {"member": r["member"], "status": r["status"], "reason": r.get("reason", "")}
        row.update({k: r["parameters"].get(k) for k in keys})
        row.update({m: (r.get("metrics") or {}).get(m) for m in metric_names})
        row["node"] = r.get("node")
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
    write_json(json_path, {**info, "members": table})
    return csv_path, json_path


def plot(folder: Path, table: list[dict], keys: list[str], metric_names: list[str]) -> Path:
    """``summary.png``: every metric against every parameter (one panel each; with one
    parameter the panels wrap into rows of three). A parameter spanning more than a factor
    of 20 is drawn on a logarithmic axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(metric, key) for metric in metric_names for key in keys]
    n_cols = min(PANELS_PER_ROW, len(panels)) if len(keys) == 1 else len(keys)
    n_rows = max(1, math.ceil(len(panels) / max(1, n_cols)))
    fig, axes = plt.subplots(
        n_rows, max(1, n_cols), figsize=(4.2 * max(1, n_cols), 3.2 * n_rows), squeeze=False
    )
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    for ax, (metric, key) in zip(axes.flat, panels, strict=False):
        good = [r for r in table if r["status"] == FINISHED and _finite(r[metric])]
        pairs = sorted((r[key], r[metric]) for r in good if _numeric(r[key]))
        if pairs:
            ax.plot([p[0] for p in pairs], [p[1] for p in pairs], "o-", ms=4)
        bad = [r[key] for r in table if r["status"] != FINISHED and _numeric(r[key])]
        if bad:
            low = ax.get_ylim()[0]
            ax.plot(bad, [low] * len(bad), "x", color="crimson", label="failed")
            ax.legend(fontsize=8)
        values = [r[key] for r in table if _numeric(r[key])]
        if values and min(values) > 0 and max(values) / min(values) > LOG_AXIS_SPAN:
            ax.set_xscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel(f"{metric.replace('_', ' ')} ({_unit(metric)})")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = folder / "summary.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _unit(metric: str) -> str:
    if metric.startswith("front_at"):
        return "m"
    return {"final_kinetic_energy": "J/m", "particle_steps_per_second": "1/s"}.get(metric, "")


def _numeric(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _finite(value) -> bool:
    return _numeric(value) and math.isfinite(value)
