#!/usr/bin/env bash
# Bakes the standard scenes three times each and prints one markdown table of medians.
# Usage: scripts/bench.sh [PENUMBRA_BINARY]   (default: build/penumbra)
# Environment: BENCH_RUNS (default 3), BENCH_THREADS (default 2), BENCH_SCENES (default below),
# BENCH_ROOM938_EPS (Feps for room938 when the default takes too long; default 0.01).
set -euo pipefail
cd "$(dirname "$0")/.."
penumbra=$(realpath "${1:-build/penumbra}")
runs=${BENCH_RUNS:-3}
threads=${BENCH_THREADS:-2}
scenes=${BENCH_SCENES:-"m1 m2 m3 m4 cornell room938"}
room938_eps=${BENCH_ROOM938_EPS:-0.01}
oracle=tebw
T=45
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Peak resident memory of one command, in KiB, written to $2; /usr/bin/time where present, else
# getrusage of the child through Python's standard library (nothing to install either way).
measure() {
  local memory_file=$1; shift
  if [[ -x /usr/bin/time ]]; then
    /usr/bin/time -f %M -o "$memory_file" "$@" >/dev/null 2>&1
  else
    /usr/bin/python3 - "$memory_file" "$@" <<'EOF'
import resource, subprocess, sys
subprocess.run(sys.argv[2:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
open(sys.argv[1], "w").write(str(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss))
EOF
  fi
}

cpu_model=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//' || true)
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
if ! git diff --quiet HEAD 2>/dev/null; then commit="$commit (with uncommitted changes)"; fi

echo "Commit $commit; machine: $(nproc) cores, ${cpu_model:-unknown CPU}; $(date -u +%Y-%m-%d);" \
     "oracle $oracle, T $T, $threads threads, median of $runs bakes."
echo
echo "| scene | Feps | patches | links | leaves | rays | refine s | solve s | total s | rays/s (refine) | peak MiB |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for scene in $scenes; do
  eps=0.01
  [[ $scene == room938 ]] && eps=$room938_eps
  for run in $(seq "$runs"); do
    out="$work/$scene-$run"
    measure "$out.mem" "$penumbra" bake "examples/$scene/$scene.obj" -o "$out" \
      --oracle "$oracle" --eps "$eps" --T "$T" --threads "$threads" --progress plain
  done
  /usr/bin/python3 - "$scene" "$eps" "$work" "$runs" <<'EOF'
import json, statistics, sys
scene, eps, work, runs = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
stats = [json.load(open(f"{work}/{scene}-{r}/stats.json")) for r in range(1, runs + 1)]
peaks = [int(open(f"{work}/{scene}-{r}.mem").read().split()[-1]) for r in range(1, runs + 1)]
median = statistics.median
refine = median(s["seconds"]["refine"] for s in stats)
solve = median(s["seconds"]["solve"] for s in stats)
total = median(s["seconds"]["total"] for s in stats)
first = stats[0]
rays = first["rays"]
rate = f"{rays / refine / 1e6:.1f} M" if rays and refine > 0 else "–"
note = "" if eps == "0.01" else " (coarser: 0.01 too slow)"
print(f"| {scene} | {eps}{note} | {first['patches']} | {first['links']:,} | {first['leaves']:,} | {rays:,} | "
      f"{refine:.3f} | {solve:.3f} | {total:.3f} | {rate} | {median(peaks) / 1024:.0f} |")
EOF
done
