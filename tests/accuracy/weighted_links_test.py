"""--weighted-links emitters against the independent path tracer: the Cornell box at Feps 0.005 with the
penumbra weight on links from the lamp alone keeps every face's mean within 1% of
tests/data/reference/cornell_faces.json (0.3% standard error; 24 Dec: worst -0.80%, face 15) with
fewer than half the links the seed's weighting of every link makes at the same Feps (241,732 against
1,757,446). Weighting no link at all (--T 0) at that Feps puts the tall block's face 15 at -1.21%:
the lamp's links are the ones that need it."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from face_means import baked_face_means

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
SCENE = os.path.join(SOURCE, "examples/cornell/cornell.obj")
REFERENCE = os.path.join(SOURCE, "tests/data/reference/cornell_faces.json")
OPTIONS = ["--eps", "0.005"]
FACE_BOUND = 0.01


def links(*options):
    with tempfile.TemporaryDirectory() as work:
        subprocess.run([CLI, "bake", SCENE, "-o", os.path.join(work, "out"), "--progress", "none", *options], check=True)
        return json.load(open(os.path.join(work, "out", "stats.json")))["links"]


def main():
    reference = json.load(open(REFERENCE))["faces"]
    failed = False
    for index, (name, mean) in enumerate(baked_face_means(CLI, SCENE, *OPTIONS, "--weighted-links", "emitters")):
        expected = np.array(reference[index]["B"])
        error = np.abs(mean / expected - 1).max()
        ok = error < FACE_BOUND
        failed |= not ok
        print(f"face {index} ({name}): {np.round(mean, 4)} against {np.round(expected, 4)}: {100 * error:.2f}%"
              f"{'' if ok else '  FAILED'}")
    emitters, every = links(*OPTIONS, "--weighted-links", "emitters"), links(*OPTIONS, "--weighted-links", "all")
    print(f"links: {emitters} weighting the lamp's, {every} weighting every link")
    if not emitters < every / 2:
        print("weighting the lamp's links alone did not halve the links")
        failed = True
    print("failed" if failed else "passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
