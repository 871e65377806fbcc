"""Plot a run's snapshots: particles coloured by pressure at three times, and the surge front.

python -m taichi_sph dam_break --no-video --snapshot-every 5 --out out/dam_break_data
python scripts/plot_snapshots.py out/dam_break_data media/dam_break_snapshots.png
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(run: Path, out: Path) -> None:
    files = sorted((run / "snapshots").glob("state_*.npz"))
    if not files:
        raise SystemExit(f"no snapshots in {run / 'snapshots'}")
    snaps = [np.load(f) for f in files]
    domain = json.loads((run / "config.json").read_text())["domain"]
    picks = [snaps[0], snaps[len(snaps) // 2], snaps[-1]]
    fig = plt.figure(figsize=(12, 6.5))
    top = [fig.add_subplot(2, 3, k + 1) for k in range(3)]
    low = min(float(np.percentile(s["pressure"], 1)) for s in picks[1:])  # t = 0: free edges
    high = max(float(np.percentile(s["pressure"], 99)) for s in picks[1:])
    for ax, s in zip(top, picks, strict=True):
        x = s["position"]
        dots = ax.scatter(
            x[:, 0], x[:, 1], c=s["pressure"], s=0.6, cmap="viridis", vmin=low, vmax=high
        )
        ax.set_xlim(domain["lower"][0], domain["upper"][0])
        ax.set_ylim(domain["lower"][1], domain["upper"][1])
        ax.set_aspect("equal")
        ax.set_title(f"t = {float(s['time']):.2f} s")
        ax.set_xlabel("x (m)")
    top[0].set_ylabel("y (m)")
    fig.colorbar(dots, ax=top, label="pressure (Pa m)", shrink=0.8)
    front = fig.add_subplot(2, 1, 2)
    t = [float(s["time"]) for s in snaps]
    fronts = [float(np.percentile(s["position"][:, 0], 99.5)) for s in snaps]
    front.plot(t, fronts, "o-")
    front.set_xlabel("t (s)")
    front.set_ylabel("surge front x (m), 99.5th percentile")
    fig.savefig(out, dpi=90, bbox_inches="tight")
    print(f"wrote {out} from {len(snaps)} snapshots")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
