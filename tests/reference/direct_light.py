"""Each face's direct light in a room whose occluders are convex, by a method that shares no code with
the solver or with path_tracer.py: at the centres of an n x n grid of cells over each face, Lambert's
exact form factor of every emitter (clipped to the point's tangent plane) times the kernel-weighted
share of m x m jittered stratified points of the emitter that the segment to them reaches past the
named convex objects (clipped against their planes). The room itself must be convex, so that its own
walls never stand between a face and an emitter. Where no occluder is in the way the answer is exact.

    python3 tests/reference/direct_light.py examples/cornell/cornell.obj --occluders short_block,tall_block \
        -o tests/data/reference/cornell_direct.json

Writes per face (OBJ f line order) `direct` = Kd x the mean direct irradiance over the cell centres
(emitted light excluded), and `form_factor` = the mean over the cell centres of each emitter's
visible form factor summed.
"""
import argparse
import json
import os
import sys

import numpy as np

# The cells are the ones face_means.py probes the bake at (same points, so the two means compare).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "accuracy"))
from face_means import cell_centres, read_faces  # noqa: E402


def face_materials(path):
    """Per OBJ f line, in order, its material's (Kd, Ke), read from the OBJ's mtllib."""
    table, used, current = {}, [], None
    for line in open(path):
        words = line.split()
        if words and words[0] == "mtllib":
            name = None
            for mline in open(os.path.join(os.path.dirname(path), words[1])):
                m = mline.split()
                if m and m[0] == "newmtl":
                    name = m[1]
                    table[name] = [np.zeros(3), np.zeros(3)]
                elif m and m[0] in ("Kd", "Ke"):
                    table[name][m[0] == "Ke"] = np.array([float(x) for x in m[1:4]])
        elif words and words[0] == "usemtl":
            current = words[1]
        elif words and words[0] == "f":
            used.append((current, *table[current]))
    return used


def unit_normal(corners):
    n = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    return n / np.linalg.norm(n)


def lambert(x, n, polygon):
    """Point-to-polygon form factor by Lambert's contour formula, the polygon clipped to x's front half-space."""
    clipped = []
    for i in range(len(polygon)):
        a, b = polygon[i], polygon[(i + 1) % len(polygon)]
        da, db = np.dot(a - x, n), np.dot(b - x, n)
        if da >= 0:
            clipped.append(a)
        if da * db < 0:
            clipped.append(a + da / (da - db) * (b - a))
    if len(clipped) < 3:
        return 0.0
    total = 0.0
    for i in range(len(clipped)):
        a, b = clipped[i] - x, clipped[(i + 1) % len(clipped)] - x
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        c = np.cross(a, b)
        s = np.linalg.norm(c)
        if s > 1e-15:
            total += np.arccos(np.clip(np.dot(a, b), -1, 1)) * np.dot(c / s, n)
    return abs(total) / (2 * np.pi)


def convex_planes(vertices, faces, obj):
    """Outward (normal, offset) planes of a closed convex object's faces."""
    polygons = [vertices[ids] for name, ids in faces if name == obj]
    if not polygons:
        raise SystemExit(f"no object named {obj}")
    centre = np.vstack(polygons).mean(axis=0)
    planes = []
    for p in polygons:
        n = unit_normal(p)
        if np.dot(p[0] - centre, n) < 0:
            n = -n
        planes.append((n, float(np.dot(n, p[0]))))
    return planes


def blocked(x, targets, occluders):
    """Per target, whether the open segment from x meets the interior of a convex occluder."""
    d = targets - x
    hit = np.zeros(len(targets), bool)
    for planes in occluders:
        enter, leave = np.zeros(len(targets)), np.ones(len(targets))
        outside = np.zeros(len(targets), bool)
        for n, offset in planes:
            num, den = offset - np.dot(x, n), d @ n
            with np.errstate(divide="ignore", invalid="ignore"):
                t = num / den
            enter = np.where(den < 0, np.maximum(enter, t), enter)
            leave = np.where(den > 0, np.minimum(leave, t), leave)
            outside |= (den == 0) & (num < 0)
        hit |= ~outside & (enter < leave - 1e-9)
    return hit


def face_direct(corners, emitters, occluders, n, m, rng):
    """Mean over the cell centres of the summed visible form factor of each emitter, and per emitter."""
    normal = unit_normal(corners)
    per_emitter = np.zeros(len(emitters))
    points = cell_centres(corners, n)
    for e, polygon in enumerate(emitters):
        en = unit_normal(polygon)
        u, v = polygon[1] - polygon[0], polygon[-1] - polygon[0]
        for x in points:
            f = lambert(x, normal, polygon)
            if f <= 0:
                continue
            if not occluders:
                per_emitter[e] += f
                continue
            # Jittered strata over the emitter's parallelogram (corners 0, 1, -1), kept where they lie on it.
            su, sv = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
            su = ((su + rng.random((m, m))) / m).ravel()
            sv = ((sv + rng.random((m, m))) / m).ravel()
            y = polygon[0] + su[:, None] * u + sv[:, None] * v
            if len(polygon) == 3:
                y = y[su + sv <= 1]
            r = y - x
            d2 = (r * r).sum(axis=1)
            k = np.clip(r @ normal, 0, None) * np.clip(-(r @ en), 0, None) / d2**2
            if k.sum() <= 0:
                continue
            visible = ~blocked(x + 1e-6 * np.sqrt(d2.max()) * normal, y, occluders)
            per_emitter[e] += f * (k * visible).sum() / k.sum()
    return per_emitter / len(points)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene")
    parser.add_argument("--occluders", default="", help="comma-separated names of the convex objects that may block light")
    parser.add_argument("--n", type=int, default=40, help="cells per side of each face's grid")
    parser.add_argument("--m", type=int, default=24, help="strata per side of each emitter, per point")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--faces", default="", help="comma-separated face indices (default: all)")
    parser.add_argument("-o", "--output", required=True)
    args = parser.parse_args()
    vertices, faces = read_faces(args.scene)
    materials = face_materials(args.scene)
    emitter_faces = [i for i, (_, _, ke) in enumerate(materials) if ke.max() > 0]
    emitters = [vertices[faces[i][1]] for i in emitter_faces]
    occluders = [convex_planes(vertices, faces, o) for o in args.occluders.split(",") if o]
    chosen = [int(i) for i in args.faces.split(",")] if args.faces else range(len(faces))
    rng = np.random.default_rng(args.seed)
    rows = []
    for i in chosen:
        obj, ids = faces[i]
        mat, kd, _ = materials[i]
        if i in emitter_faces:
            continue
        per_emitter = face_direct(vertices[ids], emitters, occluders, args.n, args.m, rng)
        irradiance = sum(materials[j][2] * f for j, f in zip(emitter_faces, per_emitter))
        rows.append({"face": i, "object": obj, "material": mat, "form_factor": float(per_emitter.sum()),
                     "direct": (kd * irradiance).tolist()})
        print(f"face {i} ({obj}): F {per_emitter.sum():.6f}, direct {np.round(kd * irradiance, 5)}", flush=True)
    command = "python3 tests/reference/direct_light.py " + " ".join(
        [args.scene] + (["--occluders", args.occluders] if args.occluders else []) +
        ["--n", str(args.n), "--m", str(args.m), "--seed", str(args.seed), "-o", args.output])
    json.dump({"command": command, "scene": args.scene, "occluders": args.occluders, "n": args.n, "m": args.m,
               "seed": args.seed,
               "quantity": "per face: Kd x the mean direct irradiance over the centres of an n x n grid of cells "
                           "(emission excluded); form_factor: the mean visible form factor to every emitter",
               "faces": rows}, open(args.output, "w"), indent=1)


if __name__ == "__main__":
    main()
