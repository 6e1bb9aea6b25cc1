#!/usr/bin/env bash
# The test suite, but for the tests labelled unsanitized, under AddressSanitizer +
# UndefinedBehaviorSanitizer, in build-asan/ (RelWithDebInfo: optimised enough for the solver tests
# to finish, with line numbers in reports).
# Exits non-zero if any test fails or a sanitizer reports an error.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=${PENUMBRA_ASAN_BUILD:-build-asan}
start=$(date +%s)
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DPENUMBRA_SANITIZE=ON >/dev/null
cmake --build "$build" -j2
suppressions="$root/tests/sanitizer/lsan.supp"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
if [[ -f "$suppressions" ]]; then export LSAN_OPTIONS="suppressions=$suppressions:print_suppressions=0"; fi
status=0
# Tests labelled unsanitized check other programs (Blender, POV-Ray, the reference path tracer) or the
# numbers, which the Release run covers; the sanitizers see only Penumbra's C++, so one bake of the
# Cornell box with every output and probes stands in for their bakes.
(cd "$build" && ctest --output-on-failure -j2 --timeout 1800 -LE unsanitized) || status=$?
outputs=$(mktemp -d)
printf 'x,y,z,nx,ny,nz\n278,0,280,0,1,0\n0.5,300,280,1,0,0\n' >"$outputs/probes.csv"
"$build/penumbra" bake examples/cornell/cornell.obj -o "$outputs/bake" --lightmaps --lightmap-res 64 --pov \
  --vertex-colors --probe "$outputs/probes.csv" --progress none || status=$?
rm -rf "$outputs"
echo "sanitize.sh: ctest under ASan/UBSan $( ((status == 0)) && echo passed || echo FAILED ) in $(($(date +%s) - start))s"
exit "$status"
