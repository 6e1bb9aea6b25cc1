"""The Cornell box's direct light per face at the defaults, against an independent integral
(tests/reference/direct_light.py: Lambert's exact form factor of the light at each cell centre times
the share of it that clears the two blocks, clipped against their planes; exact where nothing is in
the way), committed as tests/data/reference/cornell_direct.json.

Penumbra bakes the box with every reflectance times 1e-6, so that each face's radiosity is its direct
light times 1e-6 up to interreflection of relative order 1e-6; the refinement is the default's (TEBW
reads no reflectance). Every lit face must be within 1% of the integral, and the faces no point of
which sees the light must stay dark. The reference itself is first held to the exact F(light ->
floor) = 0.123153 of shared/reference-data.md."""
import json
import os
import shutil
import sys
import tempfile

import numpy as np

from face_means import baked_face_means

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
SCENE = os.path.join(SOURCE, "examples/cornell/cornell.obj")
REFERENCE = os.path.join(SOURCE, "tests/data/reference/cornell_direct.json")
SCALE = 1e-6
F_LIGHT_TO_FLOOR = 0.123153
LIGHT_AREA, FLOOR_AREA = 13650.0, 308231.04  # mm^2, from the OBJ's corners


def dimmed_copy(work):
    """The Cornell box with every Kd times SCALE, in work/; returns its OBJ."""
    shutil.copy(SCENE, work)
    with open(os.path.join(os.path.dirname(SCENE), "cornell.mtl")) as source, \
            open(os.path.join(work, "cornell.mtl"), "w") as target:
        for line in source:
            words = line.split()
            if words and words[0] == "Kd":
                line = "Kd " + " ".join(f"{float(x) * SCALE:.9g}" for x in words[1:]) + "\n"
            target.write(line)
    return os.path.join(work, "cornell.obj")


def main():
    reference = {row["face"]: row for row in json.load(open(REFERENCE))["faces"]}
    failures = []
    floor_f = reference[0]["form_factor"]
    exact = F_LIGHT_TO_FLOOR * LIGHT_AREA / FLOOR_AREA
    print(f"reference floor F(floor -> light) {floor_f:.7f} against exact {exact:.7f}")
    if not abs(floor_f / exact - 1) < 1e-3:
        failures.append(f"the reference's floor form factor {floor_f} is not the exact {exact}")
    with tempfile.TemporaryDirectory() as work:
        baked = baked_face_means(CLI, dimmed_copy(work), sampling="cells")
    brightest = max(max(row["direct"]) for row in reference.values())
    for index, (name, mean) in enumerate(baked):
        if index not in reference:
            continue  # the light
        direct = np.array(reference[index]["direct"])
        value = mean / SCALE
        if direct.max() > 0:
            error = np.abs(value / direct - 1).max()
            print(f"face {index} ({name}): {value.round(5)} against {direct.round(5)}: {100 * error:.2f}%")
            if not error < 0.01:
                failures.append(f"face {index} ({name}) direct light off by {100 * error:.2f}%")
        else:
            print(f"face {index} ({name}): sees no light; baked {value.max():.2e}")
            if not value.max() < 1e-4 * brightest:
                failures.append(f"face {index} ({name}) sees no light but bakes {value.max():.3g}")
    for failure in failures:
        print(failure)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
