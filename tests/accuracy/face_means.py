"""Each face's mean radiosity as Penumbra bakes it, read through --probe at the cell centres of a
40 x 40 grid strictly inside the face (the way every output reads the solution), beside the
independent path tracer's means (tests/reference/) for the same faces."""
import os
import subprocess
import tempfile

import numpy as np


def read_faces(path):
    """The OBJ's vertices and its faces as (object name, vertex indices), in file order."""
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


def baked_face_means(cli, scene, *options):
    """Per face of the OBJ, in file order: (object name, mean RGB radiosity of `penumbra bake` with options)."""
    vertices, faces = read_faces(scene)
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
        subprocess.run([cli, "bake", scene, "-o", os.path.join(work, "out"), "--probe", probes, "--progress", "plain",
                        *options], check=True, capture_output=True)
        values = np.loadtxt(os.path.join(work, "out", "probe.csv"), delimiter=",", skiprows=1)[:, 3:6]
    return [(name, values[owner == index].mean(axis=0)) for index, (name, _) in enumerate(faces)]
