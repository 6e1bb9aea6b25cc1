#!/usr/bin/python3
"""Bakes generated halls of growing size at the defaults and records what each cost; then plots it.

    /usr/bin/python3 docs/scale/measure_scale.py --penumbra build/penumbra --work /tmp/scale \\
        --triangles 1000,3000,10000,30000,100000

For each count it writes the hall (examples/hall/generate_hall.py, seed 1), bakes it with
`penumbra bake HALL -o OUT --progress none` plus any --bake-args, and appends a row to docs/scale/scale.csv
(series, triangles, exit code, seconds, links, elements, peak MiB, warnings), then redraws
docs/scale/time_vs_triangles.png. A bake that fails (exit 7: over the memory budget) or outlasts --timeout
is recorded with its exit code (or "timeout") and time.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
CSV = os.path.join(HERE, "scale.csv")
FIELDS = ["series", "triangles", "exit_code", "seconds", "links", "elements", "peak_mib", "memory_budget_mib", "warnings"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--penumbra", required=True)
    parser.add_argument("--work", required=True, help="folder for the halls and the bakes")
    parser.add_argument("--triangles", default="1000,3000,10000,30000,100000")
    parser.add_argument("--bake-args", default="", help="extra options for every bake, one string")
    parser.add_argument("--timeout", type=float, default=3600, help="seconds a bake may take")
    parser.add_argument("--series", default="defaults", help="the name of these settings in scale.csv and the plot")
    args = parser.parse_args()
    rows = []
    if os.path.exists(CSV):
        with open(CSV) as f:
            rows = list(csv.DictReader(f))
    for triangles in [int(t) for t in args.triangles.split(",")]:
        hall = os.path.join(args.work, f"hall{triangles}")
        subprocess.run([sys.executable, os.path.join(SOURCE, "examples", "hall", "generate_hall.py"),
                        "--triangles", str(triangles), "--seed", "1", "-o", hall], check=True)
        out = os.path.join(args.work, f"bake{triangles}_" + "".join(c if c.isalnum() else "_" for c in args.series))
        start = time.monotonic()
        peak_file = os.path.join(args.work, f"peak{triangles}.kib")
        try:
            # /usr/bin/time gives the peak of bakes that stop before writing stats.json too.
            result = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", peak_file, args.penumbra, "bake",
                                     os.path.join(hall, "hall.obj"), "-o", out, "--progress", "none", *args.bake_args.split()],
                                    capture_output=True, text=True, timeout=args.timeout)
            exit_code, message = result.returncode, result.stderr.strip().replace("\n", " | ")
        except subprocess.TimeoutExpired:
            exit_code, message = "timeout", f"stopped after --timeout {args.timeout:g} s"
        seconds = time.monotonic() - start
        row = {"series": args.series, "triangles": triangles, "exit_code": exit_code, "seconds": f"{seconds:.1f}", "links": "",
               "elements": "", "peak_mib": "", "memory_budget_mib": "", "warnings": message}
        if exit_code != "timeout":
            with open(peak_file) as f:
                row["peak_mib"] = f"{int(f.read().split()[-1]) / 1024:.0f}"
            message = "\n".join(line for line in message.split(" | ") if not line.startswith("Command exited"))
            row["warnings"] = message.replace("\n", " | ")
        if exit_code == 0:
            with open(os.path.join(out, "stats.json")) as f:
                stats = json.load(f)
            row.update(links=stats["links"], elements=stats["elements"], peak_mib=f"{stats['peak_memory_mib']:.0f}",
                       memory_budget_mib=stats["settings"]["memory-budget"], warnings=" | ".join(stats["warnings"]))
        elif exit_code != "timeout" and "memory budget of " in message:
            row["memory_budget_mib"] = message.split("memory budget of ")[1].split()[0]
        print(row, flush=True)
        rows = [r for r in rows if (r["series"], int(r["triangles"])) != (args.series, triangles)] + [row]
        rows.sort(key=lambda r: (r["series"], int(r["triangles"])))
        with open(CSV, "w", newline="") as f:
            writer = csv.DictWriter(f, FIELDS)
            writer.writeheader()
            writer.writerows(rows)
    subprocess.run([sys.executable, os.path.join(HERE, "plot_scale.py")], check=True)


if __name__ == "__main__":
    main()
