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


def stratified_points(corners, n, rng):
    """One uniform random point in each cell of an n x n grid (quads, bilinear) or in each of n^2
    sub-triangles (triangles), with each point's share of the face's area. Their weighted mean is an
    unbiased estimate of the face's mean, where cell centres are not: the 40 x 40 centres put 5.0% of
    the Cornell ceiling behind its lamp, which covers 4.39% of it."""
    if len(corners) == 4:
        j, i = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        u = ((i.ravel() + rng.random(n * n)) / n)[:, None]
        v = ((j.ravel() + rng.random(n * n)) / n)[:, None]
        c = corners
        points = (1 - u) * (1 - v) * c[0] + u * (1 - v) * c[1] + u * v * c[2] + (1 - u) * v * c[3]
        along_u = (1 - v) * (c[1] - c[0]) + v * (c[2] - c[3])
        along_v = (1 - u) * (c[3] - c[0]) + u * (c[2] - c[1])
        weights = np.linalg.norm(np.cross(along_u, along_v), axis=1)  # the bilinear map's area element
        return points, weights / weights.sum()
    a, b, c = corners
    cells = []
    for i in range(n):
        for j in range(n - i):
            cells.append((a + (b - a) * i / n + (c - a) * j / n, (b - a) / n, (c - a) / n))
            if i + j < n - 1:  # the inverted sub-triangle of the cell
                cells.append((a + (b - a) * (i + 1) / n + (c - a) * (j + 1) / n, -(b - a) / n, -(c - a) / n))
    origin, e1, e2 = (np.array(x) for x in zip(*cells))
    s, t = rng.random(len(cells)), rng.random(len(cells))
    fold = s + t > 1
    s, t = np.where(fold, 1 - s, s), np.where(fold, 1 - t, t)
    return origin + s[:, None] * e1 + t[:, None] * e2, np.full(len(cells), 1 / len(cells))


def baked_face_means(cli, scene, *options, sampling="stratified"):
    """Per face of the OBJ, in file order: (object name, mean RGB radiosity of `penumbra bake` with options),
    over stratified random points (sampling="stratified", 100 x 100 a face: the face's mean) or at the
    40 x 40 cell centres (sampling="cells": what direct_light.py integrates)."""
    vertices, faces = read_faces(scene)
    rows, owner, weights = [], [], []
    rng = np.random.default_rng(1)
    for index, (_, ids) in enumerate(faces):
        corners = vertices[ids]
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        normal /= np.linalg.norm(normal)
        if sampling == "cells":
            points = cell_centres(corners)
            share = np.full(len(points), 1 / len(points))
        else:
            points, share = stratified_points(corners, 100, rng)
        rows.append(np.hstack([points, np.tile(normal, (len(points), 1))]))
        owner += [index] * len(points)
        weights.append(share)
    owner, weights = np.array(owner), np.concatenate(weights)
    with tempfile.TemporaryDirectory() as work:
        probes = os.path.join(work, "probes.csv")
        np.savetxt(probes, np.vstack(rows), delimiter=",", fmt="%.9g", header="x,y,z,nx,ny,nz", comments="")
        subprocess.run([cli, "bake", scene, "-o", os.path.join(work, "out"), "--probe", probes, "--progress", "plain",
                        *options], check=True, capture_output=True)
        values = np.loadtxt(os.path.join(work, "out", "probe.csv"), delimiter=",", skiprows=1)[:, 3:6]
    return [(name, weights[owner == index] @ values[owner == index]) for index, (name, _) in enumerate(faces)]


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


def within(label, value, expected, bound):
    """Prints value beside expected and their relative difference per channel; whether every channel
    is within bound."""
    error = value / expected - 1
    ok = bool(np.all(np.abs(error) < bound))
    print(f"{label}: {np.round(value, 4)} against {np.round(expected, 4)}: {np.round(100 * error, 2)}% "
          f"(bound {100 * bound:g}%){'' if ok else '  FAILED'}")
    return ok
