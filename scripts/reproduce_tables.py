#!/usr/bin/python3
"""Reproduces the seed paper's Tables I-V and its 938-surface run with Penumbra's own scenes.

Prints every table as markdown on stdout (progress goes to stderr). Usage:
  scripts/reproduce_tables.py [--penumbra build/penumbra] [--work DIR] [--converged-eps 2e-3]
                              [--threads 2] [--tables 1,2,3,4,938]
The seed's numbers are printed beside Penumbra's; docs/results.md discusses the differences.
Every bake and study runs with the seed's settings (SEED_SETTINGS: each link carries its oracle's own
estimate, TEB's midpoint, outputs interpolate the leaves with no final gather, and the penumbra weight multiplies every link); --defaults runs
today's defaults instead.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EPS_TABLE_1_2 = [0.005, 0.006, 0.007, 0.008, 0.009, 0.010]
F_M1 = 0.199824895698  # exact, reference-data.md
F_M2 = 0.200043776075
RECEIVER_KD = 0.5  # m1's receiver and m2's floor
SEED_SETTINGS = ["--transport", "midpoint", "--reconstruction", "smooth", "--weighted-links", "all"]

# Feps: (CEB links, TEB links, the reduction as the seed printed it)
SEED_TABLE_1 = {0.005: (4096, 3796, "7.3%"), 0.006: (4096, 3196, "22.0%"), 0.007: (4096, 2956, "27.8%"),
                0.008: (4036, 2956, "26.8%"), 0.009: (4036, 1756, "56.5%"), 0.010: (3796, 256, "93.3%")}
SEED_TABLE_2 = {0.005: (14416, 6976, "51.6%"), 0.006: (11656, 5836, "49.9%"), 0.007: (10516, 5656, "46.2%"),
                0.008: (9046, 4246, "53.1%"), 0.009: (8296, 3676, "44.3%"), 0.010: (6976, 3256, "53.3%")}
SEED_TABLE_3 = {0.015: (276, 145, 130, 87), 0.010: (216, 69, 52, 49)}
SEED_TABLE_4_5 = {  # Feps: (time s, links, RMS x1e-7) for CEB, TEBW T=25, 35, 45
    0.015: ((291, 221, 235, 247), (112612, 70237, 75874, 81709), (7327, 4738, 2021, 1641)),
    0.010: ((406, 314, 340, 376), (180421, 109246, 123928, 143293), (7322, 1732, 917, 650)),
}


def log(message):
    print(message, file=sys.stderr, flush=True)


def shown(args):
    """The settings every run shares, as the printed commands show them."""
    return "".join(" " + word for word in args.settings)


def scene_path(name):
    return os.path.join(REPO, "examples", name, name + ".obj")


def bake(args, scene, out, *options):
    command = [args.penumbra, "bake", scene_path(scene), "-o", out, "--threads", str(args.threads),
               "--progress", "plain", *args.settings, *options]
    started = time.monotonic()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "stats.json")) as f:
        stats = json.load(f)
    stats["wall_seconds"] = time.monotonic() - started
    return stats


def mean_radiosity(stats, name):
    return next(o["mean_radiosity"][0] for o in stats["objects"] if o["name"] == name)


def study(args, scene, out, *options):
    command = [args.penumbra, "study", scene_path(scene), "-o", out, "--threads", str(args.threads),
               "--progress", "plain", *args.settings, *options]
    log("  " + " ".join(command))
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "study.csv")) as f:
        rows = list(csv.DictReader(f))
    reference_max = 0.0
    with open(os.path.join(out, "reference_grid.csv")) as f:
        for row in csv.DictReader(f):
            reference_max = max(reference_max, float(row["r"]), float(row["g"]), float(row["b"]))
    with open(os.path.join(out, "report.md")) as f:
        reference_line = next((line[len("- Reference: "):].strip().rstrip(".") for line in f
                               if line.startswith("- Reference: ")), "")
    return rows, reference_max, reference_line


def find_row(rows, oracle, eps, T=None):
    for r in rows:
        if r["oracle"] == oracle and abs(float(r["eps"]) - eps) < 1e-12 and (T is None or float(r["T"]) == T):
            return r
    raise KeyError(f"{oracle} eps {eps} T {T} not in study.csv")


def reduction(ceb, teb):
    return f"{100.0 * (ceb - teb) / ceb:.1f}%"


def tables_1_2(args, scene, seed, exact_f, receiver):
    title = "Table I, M1 (parallel unit squares)" if scene == "m1" else "Table II, M2 (perpendicular unit squares)"
    print(f"### {title}: links, CEB against TEB\n")
    print(f"Command per cell: `penumbra bake examples/{scene}/{scene}.obj -o OUT --oracle ceb|teb --eps E "
          f"--threads {args.threads}{shown(args)}`; F is the {receiver}'s mean radiosity / Kd {RECEIVER_KD} (exact {exact_f:.6f}).\n")
    print("| Feps | seed CEB | seed TEB | seed reduction (as printed) | CEB links | TEB links | reduction | CEB leaves | TEB leaves "
          "| F (CEB) | F (TEB) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for eps in EPS_TABLE_1_2:
        s = {o: bake(args, scene, os.path.join(args.work, f"{scene}_{o}_{eps}"), "--oracle", o, "--eps", str(eps))
             for o in ("ceb", "teb")}
        f = {o: mean_radiosity(s[o], receiver) / RECEIVER_KD for o in s}
        sc, st, printed = seed[eps]
        print(f"| {eps:.3f} | {sc} | {st} | {printed} | {s['ceb']['links']} | {s['teb']['links']} | "
              f"{reduction(s['ceb']['links'], s['teb']['links'])} | {s['ceb']['leaves']} | {s['teb']['leaves']} | "
              f"{f['ceb']:.4f} | {f['teb']:.4f} |")
    print()


def table_3(args, lower_bound):
    out = os.path.join(args.work, f"study_m3_{lower_bound}")
    rows, reference_max, reference = study(args, "m3", out, "--oracles", "ceb,cebw", "--eps", "0.015,0.01",
                                           "--T", "25,35,45", "--lower-bound", lower_bound)
    print(f"### Table III, M3: RMS penumbra error (x1e-4), lower bound `{lower_bound}`\n")
    print(f"Command: `penumbra study examples/m3/m3.obj -o OUT --oracles ceb,cebw --eps 0.015,0.01 --T 25,35,45 "
          f"--lower-bound {lower_bound} --threads {args.threads}{shown(args)}`. Reference: {reference}. "
          f"Penumbra's RMS is relative to the reference maximum ({reference_max:.5g}); "
          f"the absolute RMS (x1e-4, radiosity units) follows in brackets.\n")
    print("| Feps | seed CEB | seed CEBW T=25 | T=35 | T=45 | CEB | CEBW T=25 | T=35 | T=45 | links CEB / CEBW 25 / 35 / 45 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for eps in (0.015, 0.010):
        cells = [find_row(rows, "ceb", eps)] + [find_row(rows, "cebw", eps, T) for T in (25, 35, 45)]
        ours = [f"{1e4 * float(r['rms_penumbra']):.0f} [{1e4 * float(r['rms_penumbra']) * reference_max:.1f}]"
                for r in cells]
        links = " / ".join(r["links"] for r in cells)
        print(f"| {eps:.3f} | " + " | ".join(str(v) for v in SEED_TABLE_3[eps]) + " | " + " | ".join(ours) +
              f" | {links} |")
    print()


def tables_4_5(args):
    out = os.path.join(args.work, "study_m4")
    rows, reference_max, reference = study(args, "m4", out, "--oracles", "ceb,tebw", "--eps", "0.015,0.01",
                                           "--T", "25,35,45", "--receiver", "floor", "--reference", "converged",
                                           "--converged-eps", str(args.converged_eps))
    for number, eps in (("IV", 0.015), ("V", 0.010)):
        print(f"### Table {number}, M4, Feps = {eps}\n")
        print(f"Command: `penumbra study examples/m4/m4.obj -o OUT --oracles ceb,tebw --eps 0.015,0.01 --T 25,35,45 "
              f"--receiver floor --reference converged --converged-eps {args.converged_eps:g} --threads {args.threads}{shown(args)}`. "
              f"Reference: {reference}. RMS relative to the reference maximum ({reference_max:.4g}); "
              f"time is each bake's wall seconds as its own process.\n")
        cells = [find_row(rows, "ceb", eps)] + [find_row(rows, "tebw", eps, T) for T in (25, 35, 45)]
        seed_time, seed_links, seed_rms = SEED_TABLE_4_5[eps]
        print("| | CEB | TEBW T=25 | T=35 | T=45 |")
        print("|---|---|---|---|---|")
        print("| seed time (s) | " + " | ".join(map(str, seed_time)) + " |")
        print("| seed links | " + " | ".join(map(str, seed_links)) + " |")
        print("| seed RMS (x1e-7) | " + " | ".join(map(str, seed_rms)) + " |")
        print("| time (s) | " + " | ".join(f"{float(r['seconds_process']):.2f}" for r in cells) + " |")
        print("| links | " + " | ".join(r["links"] for r in cells) + " |")
        print("| RMS penumbra (x1e-4, relative) | " + " | ".join(f"{1e4 * float(r['rms_penumbra']):.1f}" for r in cells) + " |")
        print("| RMS all floor (x1e-4, relative) | " + " | ".join(f"{1e4 * float(r['rms']):.1f}" for r in cells) + " |")
        print()


def run_938(args):
    runs = [bake(args, "room938", os.path.join(args.work, f"room938_{i}"), "--oracle", "tebw", "--eps", "0.01",
                 "--T", "45") for i in range(args.runs_938)]
    stats = runs[0]
    total = statistics.median(r["seconds"]["total"] for r in runs)
    print("### The 938-surface environment, TEBW, Feps 0.01, T 45\n")
    print(f"Command: `penumbra bake examples/room938/room938.obj -o OUT --oracle tebw --eps 0.01 --T 45 "
          f"--threads {args.threads}{shown(args)}` (median of {args.runs_938}).\n")
    print("| | patches | time | links |")
    print("|---|---|---|---|")
    print("| seed (200 MHz R4400) | 938 | about 162 min | 640,709 |")
    print(f"| Penumbra | {stats['patches']} | {total:.1f} s | {stats['links']:,} |")
    print()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--penumbra", default=os.path.join(REPO, "build", "penumbra"))
    parser.add_argument("--work", help="directory for the bakes and studies (default: a temporary one)")
    parser.add_argument("--converged-eps", type=float, default=2e-3,
                        help="Feps of M4's converged CEB reference (the seed's 1e-5 is out of reach on 2 cores: "
                             "1e-3 already takes 6 minutes and 6.4 GiB)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--runs-938", type=int, default=1)
    parser.add_argument("--tables", default="1,2,3,4,938", help="which to run: 1, 2, 3, 4 (IV and V), 938")
    parser.add_argument("--defaults", action="store_true",
                        help="today's defaults (independent transport, final gather) instead of the seed's settings")
    args = parser.parse_args()
    args.settings = [] if args.defaults else SEED_SETTINGS
    args.penumbra = os.path.abspath(args.penumbra)
    tables = set(args.tables.split(","))
    with tempfile.TemporaryDirectory() as temporary:
        args.work = os.path.abspath(args.work or temporary)
        os.makedirs(args.work, exist_ok=True)
        commit = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True).stdout.strip() or "unknown"
        cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
                   "unknown CPU")
        print(f"Commit {commit}; machine: {os.cpu_count()} cores, {cpu}; {args.threads} threads per bake.\n")
        if "1" in tables:
            log("Table I")
            tables_1_2(args, "m1", SEED_TABLE_1, F_M1, "receiver")
        if "2" in tables:
            log("Table II")
            tables_1_2(args, "m2", SEED_TABLE_2, F_M2, "floor")
        if "3" in tables:
            log("Table III")
            table_3(args, "sampled")
            table_3(args, "zero")
        if "4" in tables:
            log("Tables IV and V")
            tables_4_5(args)
        if "938" in tables:
            log("938 surfaces")
            run_938(args)


if __name__ == "__main__":
    main()
