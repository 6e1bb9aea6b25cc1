#!/usr/bin/env bash
# Fuzzes the scene loader for SECONDS (default 60) with libFuzzer + ASan/UBSan, in build-fuzz/,
# starting from a copy of tests/fuzz/corpus (the seeds stay as they are). Exits non-zero on any crash,
# leak, timeout or out-of-memory; crash inputs are kept in build-fuzz/crashes/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
build=build-fuzz
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPENUMBRA_FUZZ=ON >/dev/null
cmake --build "$build" -j2 --target scene_fuzzer
corpus="$build/corpus"
rm -rf "$corpus"
mkdir -p "$corpus" "$build/crashes"
cp tests/fuzz/corpus/* "$corpus/"
status=0
"$build/scene_fuzzer" "$corpus" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$build/crashes/" -print_final_stats=1 >"$build/fuzz.log" 2>&1 || status=$?
runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/fuzz.log" | grep -o '[0-9]*$' || echo "?")
if ((status == 0)); then
  echo "fuzz.sh: no crash in ${seconds}s ($runs inputs run, corpus $(ls "$corpus" | wc -l) files)"
else
  tail -n 40 "$build/fuzz.log"
  echo "fuzz.sh: FAILED (exit $status) after $runs inputs; see $build/fuzz.log and $build/crashes/"
fi
exit "$status"
