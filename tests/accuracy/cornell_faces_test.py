"""The Cornell box at the defaults against the independent path tracer (tests/reference/): each face's
mean radiosity (face_means.py) against tests/data/reference/cornell_faces.json (0.3% standard error),
and the same box without its blocks against cornell_empty_faces.json (0.2%), where the ceiling's light
is all interreflection. The bounds are what the solver reaches today (the goal is 1%). Each is broken
by one of two biases it once had: the samples' own mean (--transport mean, biased low by the samples
that accepted each link: floor 1.8%, worst 5.1%, mean 2.6%, empty box 2.8%), and form-factor sums
capped at 1 in an open scene, which darkened every receiver that sees surfaces almost all round
(mean 1.78%, empty box 1.19%)."""
import json
import os
import sys

import numpy as np

from face_means import baked_face_means

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
CASES = [
    # scene, reference, bound on the floor, on every face, on the mean over faces
    ("examples/cornell/cornell.obj", "tests/data/reference/cornell_faces.json", 0.008, 0.038, 0.013),
    ("tests/data/scenes/cornell_empty.obj", "tests/data/reference/cornell_empty_faces.json", 0.0105, 0.0105, 0.0105),
]


def check(scene, reference_file, floor_bound, face_bound, mean_bound):
    reference = json.load(open(os.path.join(SOURCE, reference_file)))["faces"]
    baked = baked_face_means(CLI, os.path.join(SOURCE, scene))
    assert len(reference) == len(baked), "the reference was made from another version of the scene"
    failures, errors = [], []
    for index, (name, mean) in enumerate(baked):
        if reference[index]["material"] == "light":
            continue
        exact = np.array(reference[index]["B"])
        error = np.abs(mean / exact - 1).max()
        errors.append(error)
        bound = floor_bound if name == "floor" else face_bound
        print(f"{scene} face {index} ({name}): {mean.round(4)} against {exact.round(4)}: {100 * error:.2f}% (bound {100 * bound:g}%)")
        if not error < bound:
            failures.append(f"{scene} face {index} ({name}) off by {100 * error:.2f}%")
    mean_error = float(np.mean(errors))
    print(f"{scene}: mean over faces {100 * mean_error:.2f}% (bound {100 * mean_bound:g}%)")
    if not mean_error < mean_bound:
        failures.append(f"{scene}: mean error {100 * mean_error:.2f}%")
    return failures


def main():
    failed_cases = 0
    for case in CASES:
        failures = check(*case)
        for failure in failures:
            print(failure)
        failed_cases += bool(failures)
    print(f"{len(CASES) - failed_cases} passed, {failed_cases} failed")
    return 1 if failed_cases else 0


if __name__ == "__main__":
    sys.exit(main())
