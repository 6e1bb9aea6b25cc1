#!/bin/sh
# Makes the installable Blender add-on: a zip holding the package penumbra/ (the repository's
# blender_addon/ folder). Usage: scripts/build_addon.sh [OUTPUT.zip]
# (default build/penumbra-blender-addon.zip). With PENUMBRA_EXECUTABLE=path/to/penumbra the
# executable goes in too: the add-on looks for it beside itself when it is not on PATH.
set -eu
repository=$(cd "$(dirname "$0")/.." && pwd)
output=${1:-"$repository/build/penumbra-blender-addon.zip"}
mkdir -p "$(dirname "$output")"
python3 - "$repository/blender_addon" "$output" "${PENUMBRA_EXECUTABLE:-}" <<'PYTHON'
import os
import sys
import zipfile

source, output, executable = sys.argv[1:4]
with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
    for folder, folders, files in os.walk(source):
        folders[:] = sorted(name for name in folders if name != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                archive.write(path, os.path.join("penumbra", os.path.relpath(path, source)))
    if executable:
        archive.write(executable, "penumbra/penumbra")
PYTHON
echo "$output"
