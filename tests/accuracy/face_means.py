"""Each face's mean radiosity as Penumbra bakes it, read through --probe at the cell centres of a
40 x 40 grid strictly inside the face (the way every output reads the solution), beside the
independent path tracer's means (tests/reference/) for the same faces; and a bake read at the cells
of one of the path tracer's receiver grids."""
import json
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


def baked_reference_grid(cli, source, reference_csv, *options):
    """The path tracer's grid (reference_csv, its JSON beside it) and `penumbra bake` of its scene probed
    at the same cell centres: (cells with columns i, j, r, g, b, ...; baked RGB per cell)."""
    grid = json.load(open(os.path.join(source, os.path.splitext(reference_csv)[0] + ".json")))
    cells = np.loadtxt(os.path.join(source, reference_csv), delimiter=",", skiprows=1)
    n = grid["n"]
    points = (np.array(grid["origin"]) + ((cells[:, 0] + 0.5) / n)[:, None] * np.array(grid["u_axis"])
              + ((cells[:, 1] + 0.5) / n)[:, None] * np.array(grid["v_axis"]))
    with tempfile.TemporaryDirectory() as work:
        probes = os.path.join(work, "probes.csv")
        np.savetxt(probes, np.hstack([points, np.tile(grid["normal"], (len(points), 1))]), delimiter=",",
                   fmt="%.9g", header="x,y,z,nx,ny,nz", comments="")
        subprocess.run([cli, "bake", os.path.join(source, grid["scene"]), "-o", os.path.join(work, "out"),
                        "--probe", probes, "--progress", "none", *options], check=True)
        baked = np.loadtxt(os.path.join(work, "out", "probe.csv"), delimiter=",", skiprows=1, ndmin=2)[:, 3:6]
    return cells, baked


def grid_rms(cells, baked, chosen=None):
    """RMS over the chosen cells (all lit ones by default) of each cell's worst channel, relative to the
    reference's maximum: the study's report measure."""
    reference = cells[:, 2:5]
    valid = reference.max(axis=1) > 0
    chosen = valid if chosen is None else chosen & valid
    return float(np.sqrt((np.abs(baked - reference)[chosen].max(axis=1) ** 2).mean()) / reference[valid].max())
