#!/usr/bin/env bash
# Quick start: install, build, bake the bundled Cornell box to every output, render it with POV-Ray.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
out=out/cornell
build/penumbra bake examples/cornell/cornell.obj -o "$out" --vertex-colors --lightmaps --pov \
  --camera examples/cornell/camera.json --exposure 2
(cd "$out" && povray +Iscene.pov +Ocornell.png +W512 +H512 -D +A0.1 Display=off Verbose=off >povray.log 2>&1 && rm povray.log)
echo "results in $out: stats.json, mesh.ply, mesh.gltf, lightmaps/*.exr, cornell_lightmapped.obj, scene.pov, cornell.png"
