#!/usr/bin/python3
"""Plots docs/scale/scale.csv: bake time against triangle count, log-log, one line per series of settings,
with the fitted slope of the bakes that finished. Writes docs/scale/time_vs_triangles.png."""
import csv
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    with open(os.path.join(HERE, "scale.csv")) as f:
        rows = list(csv.DictReader(f))
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    for series, colour in zip(sorted({r["series"] for r in rows}, reverse=True), ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")):
        finished = [r for r in rows if r["series"] == series and r["exit_code"] == "0"]
        stopped = [r for r in rows if r["series"] == series and r["exit_code"] != "0"]
        t = np.array([float(r["triangles"]) for r in finished])
        s = np.array([float(r["seconds"]) for r in finished])
        label = series
        if len(t) >= 2:
            slope, _ = np.polyfit(np.log(t), np.log(s), 1)
            label += f" (slope {slope:.2f})"
        ax.loglog(t, s, "o-", color=colour, label=label)
        for r in finished:
            ax.annotate(f"{float(r['peak_mib']):.0f} MiB", (float(r["triangles"]), float(r["seconds"])),
                        textcoords="offset points", xytext=(5, -12), fontsize=8)
        if stopped:
            ax.loglog([float(r["triangles"]) for r in stopped], [float(r["seconds"]) for r in stopped], "x", color=colour,
                      markersize=9, label=f"{series}: did not finish")
            for r in stopped:
                ax.annotate(r["exit_code"] if r["exit_code"] == "timeout" else f"exit {r['exit_code']}",
                            (float(r["triangles"]), float(r["seconds"])), textcoords="offset points", xytext=(5, 5),
                            fontsize=8)
    ax.axhline(60, color="green", linewidth=0.8, linestyle=":", label="goal for 100k: 60 s")
    ax.set_xlabel("triangles")
    ax.set_ylabel("bake wall time, s (2 cores)")
    ax.set_title("Penumbra on generated halls")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(os.path.join(HERE, "time_vs_triangles.png"), dpi=110)


if __name__ == "__main__":
    main()
