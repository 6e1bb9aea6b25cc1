"""The Cornell box at the defaults against the independent path tracer (tests/reference/): each face's
mean radiosity, read through --probe at a 40 x 40 grid of cell centres strictly inside the face, the
way every output reads the solution, against tests/data/reference/cornell_faces.json (0.3% standard
error). The bounds are what the solver reaches today (the goal is 1%); the seed's TEB midpoint was off
by up to 28.6% on the blocks' sides."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
SCENE = os.path.join(SOURCE, "examples/cornell/cornell.obj")
REFERENCE = os.path.join(SOURCE, "tests/data/reference/cornell_faces.json")
WORST_FACE = 0.06      # every face but the emitter
FLOOR = 0.03           # the floor, which lightmap users look at most


def read_faces(path):
    vertices, faces, name = [], [], None
    for line in open(path):
        words = line.split()
        if not words:
            continue
        if words[0] == "v":
            vertices.append([float(x) for x in words[1:4]])
        elif words[0] == "o":
            name = words[1]
        elif words[0] == "f":
            faces.append((name, [int(w.split("/")[0]) - 1 for w in words[1:]]))
    return np.array(vertices), faces


def cell_centres(corners, n=40):
    """Cell centres of an n x n grid (quads, bilinear) or of n^2 sub-triangles (triangles): none on an edge."""
    if len(corners) == 4:
        g = (np.arange(n) + 0.5) / n
        u, v = np.meshgrid(g, g, indexing="ij")
        u, v = u.ravel()[:, None], v.ravel()[:, None]
        return (1 - u) * (1 - v) * corners[0] + u * (1 - v) * corners[1] + u * v * corners[2] + (1 - u) * v * corners[3]
    a, b, c = corners
    points = []
    for i in range(n):
        for j in range(n - i):
            points.append(a + (b - a) * (i + 1 / 3) / n + (c - a) * (j + 1 / 3) / n)
            if i + j < n - 1:
                points.append(a + (b - a) * (i + 2 / 3) / n + (c - a) * (j + 2 / 3) / n)
    return np.array(points)


def main():
    vertices, faces = read_faces(SCENE)
    reference = json.load(open(REFERENCE))["faces"]
    assert len(reference) == len(faces), "the reference was made from another version of the scene"
    rows, owner = [], []
    for index, (_, ids) in enumerate(faces):
        corners = vertices[ids]
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        normal /= np.linalg.norm(normal)
        points = cell_centres(corners)
        rows.append(np.hstack([points, np.tile(normal, (len(points), 1))]))
        owner += [index] * len(points)
    owner = np.array(owner)
    with tempfile.TemporaryDirectory() as work:
        probes = os.path.join(work, "probes.csv")
        np.savetxt(probes, np.vstack(rows), delimiter=",", fmt="%.9g", header="x,y,z,nx,ny,nz", comments="")
        subprocess.run([CLI, "bake", SCENE, "-o", os.path.join(work, "out"), "--probe", probes, "--progress", "plain"],
                       check=True, capture_output=True)
        values = np.loadtxt(os.path.join(work, "out", "probe.csv"), delimiter=",", skiprows=1)[:, 3:6]
    failures = []
    for index, (name, _) in enumerate(faces):
        if reference[index]["material"] == "light":
            continue
        mean = values[owner == index].mean(axis=0)
        exact = np.array(reference[index]["B"])
        error = np.abs(mean / exact - 1).max()
        bound = FLOOR if name == "floor" else WORST_FACE
        print(f"face {index} ({name}): {mean.round(4)} against {exact.round(4)}: {100 * error:.2f}% (bound {100 * bound:g}%)")
        if not error < bound:
            failures.append(index)
    if failures:
        print(f"faces off by more than their bound: {failures}")
        return 1
    print("1 passed, 0 failed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
