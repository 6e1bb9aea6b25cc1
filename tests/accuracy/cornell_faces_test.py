"""The Cornell box at the defaults against the independent path tracer (tests/reference/): each face's
mean radiosity (face_means.py) against tests/data/reference/cornell_faces.json (0.3% standard error),
and the same box without its blocks against cornell_empty_faces.json (0.2%), where the ceiling's light
is all interreflection. The bound on every face is the issue's goal, 1%; the others are what the solver
reaches today. Each is broken by one of two biases it once had: the samples' own mean (--transport mean, biased low by the samples
that accepted each link: floor 1.8%, worst 5.1%, mean 2.6%, empty box 2.8%), and form-factor sums
capped at 1 in an open scene, which darkened every receiver that sees surfaces almost all round
(mean 1.78%, empty box 1.19%). The mean is also broken without the weighting by uncovered share (1.06%: the
floor under the blocks and the ceiling behind the lamp, averaged into coarse elements, darken what
sees them), and points there, which the reference holds at 0, must read 0. The floor's texels along
the three walls, against the path tracer's 64 x 64 grid (tests/data/reference/cornell_floor_grid.csv),
catch a gather that blends a neighbouring leaf's share of a wall's light into light it gathers itself
(each wall's row off by up to 15% on average; 4.4% today), and which also left the short block's
face 11 3.7% bright and the mean over faces at 0.94%; and the whole grid's RMS catches a gather that
decides each link's shadow rays by its own bound alone, which leaves the floor beside the blocks lit
by many dim links that the blocks hide (1.31%). The bound on every face is the issue's goal, 1%: it
holds since --gather-eps became 0.005 (22 Dec: worst 0.70%, mean 0.34%; 0.71% and 0.37% since crossed
receivers stop at ten times the minimum area); at 0.02 the worst face was the tall block's face 16 at
-1.60% (blue), the mean 0.62%. Without the gather at the leaves (--leaf-gather off) the worst face is
+2.19% (face 11) and the mean 0.72%. With every link weighted at Feps 0.01 (the defaults until 24 Dec)
it held for the default draw of the samples alone (seed 1 put face 15 at -1.18%); at today's defaults
(--weighted-links emitters, Feps 0.004) the Cornell box is checked at seeds 0-4: worst 0.71-0.89%,
mean 0.45-0.47% in this measure (24 Dec).
Faces are read at stratified random points (face_means.stratified_points), whose mean is the face's:
the 40 x 40 cell centres read until 22 Dec put 5.0% of the ceiling behind the lamp, which covers
4.39% of it, and so read the ceiling 0.6% dark whatever was baked."""
import subprocess
import tempfile
import json
import os
import sys

import numpy as np

from face_means import baked_face_means, baked_reference_grid, grid_rms

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
CASES = [
    # scene, reference, bound on the floor, on every face, on the mean over faces, draws of the samples
    ("examples/cornell/cornell.obj", "tests/data/reference/cornell_faces.json", 0.008, 0.01, 0.005, range(5)),
    ("tests/data/scenes/cornell_empty.obj", "tests/data/reference/cornell_empty_faces.json", 0.008, 0.008, 0.008, [0]),
]


def check(scene, reference_file, floor_bound, face_bound, mean_bound, seeds):
    return [failure for seed in seeds for failure in check_draw(scene, reference_file, floor_bound, face_bound, mean_bound, seed)]


def check_draw(scene, reference_file, floor_bound, face_bound, mean_bound, seed):
    reference = json.load(open(os.path.join(SOURCE, reference_file)))["faces"]
    baked = baked_face_means(CLI, os.path.join(SOURCE, scene), "--seed", str(seed))
    scene = f"{scene} (seed {seed})"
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


# Points no light reaches: the floor at the middle of each block's footprint, under the block, and
# the ceiling above the lamp, which hangs 0.1 mm below it facing down (x, y, z, normal).
BURIED_POINTS = [(186, 0, 169, 0, 1, 0), (368, 0, 351, 0, 1, 0), (278, 548.8, 279.5, 0, -1, 0)]


def buried_points():
    """Failures where a point no light reaches reads anything but 0."""
    with tempfile.TemporaryDirectory() as work:
        probes = os.path.join(work, "probes.csv")
        np.savetxt(probes, np.array(BURIED_POINTS, float), delimiter=",", fmt="%.9g", header="x,y,z,nx,ny,nz", comments="")
        subprocess.run([CLI, "bake", os.path.join(SOURCE, "examples/cornell/cornell.obj"), "-o", os.path.join(work, "out"),
                        "--probe", probes, "--progress", "none"], check=True)
        values = np.loadtxt(os.path.join(work, "out", "probe.csv"), delimiter=",", skiprows=1, ndmin=2)[:, 3:6]
    failures = []
    for point, value in zip(BURIED_POINTS, values):
        print(f"buried point {point[:3]}: {value}")
        if not np.all(value == 0):
            failures.append(f"the point {point[:3]}, which no light reaches, reads {value}")
    return failures


# Per wall: (name, which grid cells lie along it); bounds on each channel's mean error over them and on its RMS.
WALL_ROWS = [("red wall", lambda i, j: i == 0), ("green wall", lambda i, j: i == 63), ("back wall", lambda i, j: j == 63)]
WALL_MEAN_BOUND, WALL_RMS_BOUND = 0.05, 0.10
# The whole grid: RMS over cells of each cell's worst channel, relative to the reference's maximum (the
# study's report measure). 1.31% when each link's shadow rays were decided alone, by its own bound.
GRID_RMS_BOUND = 0.01


def floor_grid():
    """Failures where the floor's texels are off the reference grid: along each wall, and as a whole."""
    cells, baked = baked_reference_grid(CLI, SOURCE, "tests/data/reference/cornell_floor_grid.csv")
    i, j, reference = cells[:, 0], cells[:, 1], cells[:, 2:5]
    failures = []
    for name, row in WALL_ROWS:
        chosen = row(i, j) & (reference.max(axis=1) > 0)
        error = baked[chosen] / reference[chosen] - 1
        mean, rms = error.mean(axis=0), np.sqrt((error ** 2).mean(axis=0))
        print(f"floor along the {name}: mean error {100 * mean.round(4)}%, RMS {100 * rms.round(4)}% over {chosen.sum()} texels "
              f"(bounds {100 * WALL_MEAN_BOUND:g}%, {100 * WALL_RMS_BOUND:g}%)")
        if not (np.all(np.abs(mean) < WALL_MEAN_BOUND) and np.all(rms < WALL_RMS_BOUND)):
            failures.append(f"the floor along the {name} is off by {100 * mean.round(4)}% on average, RMS {100 * rms.round(4)}%")
    rms = grid_rms(cells, baked)
    print(f"floor grid: RMS {100 * rms:.2f}% of the maximum (bound {100 * GRID_RMS_BOUND:g}%)")
    if not rms < GRID_RMS_BOUND:
        failures.append(f"the floor grid is off by {100 * rms:.2f}% RMS")
    return failures


def main():
    failed_cases = 0
    for failure in floor_grid():
        print(failure)
        failed_cases += 1
    for failure in buried_points():
        print(failure)
        failed_cases += 1
    for case in CASES:
        failures = check(*case)
        for failure in failures:
            print(failure)
        failed_cases += bool(failures)
    print(f"{failed_cases} failed")
    return 1 if failed_cases else 0


if __name__ == "__main__":
    sys.exit(main())
