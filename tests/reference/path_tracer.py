"""A small Monte Carlo path tracer in numpy: an independent reference for the radiosity solver.

It shares no code with the project: it reads OBJ/MTL itself and intersects rays with the polygons'
triangles analytically. Conventions (those of README.md "Scene conventions"):

- Quantity: radiosity B (exitance, per unit area), the solution of
      B(x) = Ke(x) + Kd(x) * H(x),   H(x) = integral over surfaces of B(y) cos(x) cos(y) / (pi r^2) V dA,
  H being the irradiance. "Direct" is the one-bounce part Ke(x) + Kd(x) * H_emitted(x), where
  H_emitted counts only the emitters' own Ke.
- MTL: Kd is the diffuse reflectance, Ke the emitted radiosity, per RGB channel; missing lines are 0.
  A face needs a defined material: there is no default one.
- Surfaces are one-sided: the front is the side from which the corners run counter-clockwise. A
  ray reaching a back face is absorbed there; an emitter emits from its front only. Every face,
  front or back, blocks light.
- Objects are named by `o`, else by `g`, else by the file's stem; faces with the same name join one
  object. Each `f` polygon is a face: triangles are kept, larger polygons are ear-clipped in their
  plane, clipping the ear with the shortest diagonal first (a non-planar quad splits along its
  shorter diagonal).
- Estimator: from each point, next-event estimation picks an emitter triangle in proportion to its
  area times its summed Ke and a uniform point on it; a cosine-distributed ray continues the path.
  Both strategies count emission, weighted by the balance heuristic: every contribution is then
  bounded by Ke, whereas pure area sampling has infinite variance where an emitter meets a receiver
  at an edge (the closed boxes). Paths run unabridged until their throughput drops below
  `roulette_throughput`, then Russian roulette keeps them unbiased: there is no truncation error.
- Rays start 1e-7 of the scene's bounding-box diagonal off the surface, along its front normal.
- Deterministic: every face or batch of points draws from numpy's Generator seeded with (seed,
  pilot or final run, index of the face or of the batch's first point).
  Every mean comes with its standard error (sample standard deviation / sqrt(samples)).

Command line (`python3 path_tracer.py -h`); each writes means and standard errors of B (and of
its direct part), with N paths per item, or, with --target-error, as many as a pilot of N says:
  faces SCENE.obj --samples N -o out.json                        per face and per object means
  points SCENE.obj probes.csv --samples N -o out.csv             at points (x,y,z,nx,ny,nz rows)
  grid SCENE.obj --receiver floor --n 64 --samples N -o out.csv  at a planar object's cell centres
"""

import argparse
import csv
import dataclasses
import json
import math
import os
import re
import shlex
import sys
import time

import numpy as np

# Rays leave a surface this far off it, relative to the scene's bounding-box diagonal.
RAY_OFFSET = 1e-7
# A point lies on a face when within this distance of its plane, relative to the diagonal.
ON_SURFACE = 1e-6
# Points traced and written together by the points and grid commands (a 64 x 64 grid's row).
POINT_BLOCK = 64
# Rays x triangles handled at once: the intersection arrays stay in cache.
RAY_CHUNK_ELEMENTS = 1 << 17


@dataclasses.dataclass(frozen=True)
class Scene:
    """Polygons as read from OBJ, their triangles, and the materials' Kd and Ke."""

    path: str
    object_names: list
    material_names: list
    material_kd: np.ndarray  # (materials, 3)
    material_ke: np.ndarray  # (materials, 3)
    face_object: np.ndarray  # (faces,) index into object_names
    face_material: np.ndarray  # (faces,) index into material_names
    face_line: np.ndarray  # (faces,) OBJ line of the `f`
    face_corners: list  # per face, (corners, 3)
    face_area: np.ndarray  # (faces,)
    triangles: np.ndarray  # (triangles, 3 corners, 3)
    triangle_face: np.ndarray  # (triangles,)

    def with_material(self, name, kd=None, ke=None):
        """The same scene with material `name` given another Kd and/or Ke."""
        index = self.material_names.index(name)
        material_kd, material_ke = self.material_kd.copy(), self.material_ke.copy()
        if kd is not None:
            material_kd[index] = kd
        if ke is not None:
            material_ke[index] = ke
        return dataclasses.replace(self, material_kd=material_kd, material_ke=material_ke)

    def object_index(self, name):
        return self.object_names.index(name)

    @property
    def face_kd(self):
        return self.material_kd[self.face_material]

    @property
    def face_ke(self):
        return self.material_ke[self.face_material]

    @property
    def diagonal(self):
        points = self.triangles.reshape(-1, 3)
        return float(np.linalg.norm(points.max(0) - points.min(0)))


def newell_vector(corners):
    """Twice the vector area of a polygon, about its mean corner."""
    c = corners - corners.mean(0)
    return np.cross(c, np.roll(c, -1, axis=0)).sum(0)


def _turn(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def triangulate(corners):
    """Corner index triples covering the polygon, by ear clipping in its plane (shortest diagonal first)."""
    n = len(corners)
    if n == 3:
        return [(0, 1, 2)]
    normal = newell_vector(corners)
    normal = normal / np.linalg.norm(normal)
    least_aligned_axis = np.eye(3)[np.argmin(np.abs(normal))]
    u = np.cross(normal, least_aligned_axis)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    flat = np.stack([(corners - corners[0]) @ u, (corners - corners[0]) @ v], axis=1)
    remaining = list(range(n))
    triangles = []
    while len(remaining) > 3:
        m = len(remaining)
        best, best_diagonal, most_convex, most_turn = None, math.inf, 0, -math.inf
        for k in range(m):
            a, b, c = remaining[k - 1], remaining[k], remaining[(k + 1) % m]
            turn = _turn(flat[a], flat[b], flat[c])
            if turn > most_turn:
                most_convex, most_turn = k, turn
            if turn <= 0:
                continue
            others = [p for p in remaining if p not in (a, b, c)]
            inside = any(_turn(flat[a], flat[b], flat[p]) >= 0 and _turn(flat[b], flat[c], flat[p]) >= 0
                         and _turn(flat[c], flat[a], flat[p]) >= 0 for p in others)
            diagonal = np.linalg.norm(corners[c] - corners[a])
            if not inside and diagonal < best_diagonal:
                best, best_diagonal = k, diagonal
        k = most_convex if best is None else best
        triangles.append((remaining[k - 1], remaining[k], remaining[(k + 1) % m]))
        remaining.pop(k)
    triangles.append(tuple(remaining))
    return triangles


def read_mtl(path, materials):
    name = None
    with open(path) as f:
        for line in f:
            words = line.split("#", 1)[0].split()
            if not words:
                continue
            if words[0] == "newmtl":
                name = " ".join(words[1:])
                materials[name] = [np.zeros(3), np.zeros(3)]
            elif words[0] in ("Kd", "Ke") and name is not None:
                values = [float(w) for w in words[1:4]]
                colour = np.array(values * 3 if len(values) == 1 else values, dtype=float)
                materials[name][0 if words[0] == "Kd" else 1] = colour


def load_obj(path):
    """Reads an OBJ scene and the MTL files it names (relative to the OBJ's folder)."""
    folder = os.path.dirname(os.path.abspath(path))
    stem = os.path.splitext(os.path.basename(path))[0]
    vertices, materials = [], {}
    object_names, material_names = [], []
    faces = []  # (object, material, line, corner indices)
    object_name = group_name = None
    current_object, current_material = None, None
    with open(path) as f:
        for number, line in enumerate(f, 1):
            words = line.split("#", 1)[0].split()
            if not words:
                continue
            keyword = words[0]
            if keyword == "v":
                vertices.append([float(w) for w in words[1:4]])
            elif keyword == "f":
                if current_object is None:
                    name = object_name or group_name or stem
                    if name not in object_names:
                        object_names.append(name)
                    current_object = object_names.index(name)
                if current_material is None:
                    raise ValueError(f"{path}:{number}: a face before any usemtl")
                indices = []
                for word in words[1:]:
                    i = int(word.split("/")[0])
                    i = i - 1 if i > 0 else len(vertices) + i
                    if not 0 <= i < len(vertices):
                        raise ValueError(f"{path}:{number}: vertex {word} is out of range")
                    if not indices or i != indices[-1]:
                        indices.append(i)
                while len(indices) > 1 and indices[0] == indices[-1]:
                    indices.pop()
                if len(indices) < 3:
                    raise ValueError(f"{path}:{number}: a face needs 3 distinct corners")
                faces.append((current_object, current_material, number, indices))
            elif keyword == "o":
                object_name, current_object = " ".join(words[1:]), None
            elif keyword == "g":
                group_name, current_object = " ".join(words[1:]), None
            elif keyword == "usemtl":
                name = " ".join(words[1:])
                if name not in materials:
                    raise ValueError(f"{path}:{number}: material '{name}' is not defined")
                if name not in material_names:
                    material_names.append(name)
                current_material = material_names.index(name)
            elif keyword == "mtllib":
                for library in words[1:]:
                    read_mtl(os.path.join(folder, library), materials)
    vertices = np.array(vertices, dtype=float)
    face_corners, face_area, triangles, triangle_face = [], [], [], []
    for index, (_, _, number, corner_indices) in enumerate(faces):
        corners = vertices[corner_indices]
        pieces = [corners[list(t)] for t in triangulate(corners)]
        area = sum(0.5 * np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])) for p in pieces)
        if not area > 0:
            raise ValueError(f"{path}:{number}: a face without area")
        face_corners.append(corners)
        face_area.append(area)
        triangles.extend(pieces)
        triangle_face.extend([index] * len(pieces))
    kd = np.array([materials[m][0] for m in material_names]).reshape(-1, 3)
    ke = np.array([materials[m][1] for m in material_names]).reshape(-1, 3)
    return Scene(path=path, object_names=object_names, material_names=material_names,
                 material_kd=kd, material_ke=ke,
                 face_object=np.array([f[0] for f in faces]), face_material=np.array([f[1] for f in faces]),
                 face_line=np.array([f[2] for f in faces]), face_corners=face_corners,
                 face_area=np.array(face_area), triangles=np.array(triangles),
                 triangle_face=np.array(triangle_face))


def _basis(n):
    """Two unit tangents completing each unit normal to an orthonormal frame (Duff et al. 2017)."""
    sign = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t1 = np.stack([1 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    t2 = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return t1, t2


def cosine_directions(n, rng):
    """Directions about the unit normals n with density cos / pi."""
    r1, r2 = rng.random(len(n)), rng.random(len(n))
    radius, phi = np.sqrt(r2), 2 * np.pi * r1
    t1, t2 = _basis(n)
    return (t1 * (radius * np.cos(phi))[:, None] + t2 * (radius * np.sin(phi))[:, None]
            + n * np.sqrt(np.maximum(0.0, 1 - r2))[:, None])


def triangle_points(corners, rng):
    """Uniform points on triangles given as (count, 3 corners, 3)."""
    s, r = np.sqrt(rng.random(len(corners))), rng.random(len(corners))
    return (corners[:, 0] * (1 - s)[:, None] + corners[:, 1] * (s * (1 - r))[:, None]
            + corners[:, 2] * (s * r)[:, None])


class PathTracer:
    def __init__(self, scene, roulette_throughput=0.1, direct_only=False):
        """direct_only: end every path at its first vertex, so that B is its direct part (faster)."""
        self.scene = scene
        self.roulette_throughput = roulette_throughput
        self.direct_only = direct_only
        tri = scene.triangles
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        cross = np.cross(e1, e2)
        self.area = 0.5 * np.linalg.norm(cross, axis=1)
        self.normal = cross / np.linalg.norm(cross, axis=1)[:, None]
        # Dual edge vectors: for p in the plane, (p - v0).du and (p - v0).dv are p's barycentrics.
        du = np.cross(e2, self.normal)
        du /= np.einsum("ij,ij->i", du, e1)[:, None]
        dv = np.cross(self.normal, e1)
        dv /= np.einsum("ij,ij->i", dv, e2)[:, None]
        self.dual_u, self.dual_v = du, dv
        self.plane_offset = np.einsum("ij,ij->i", self.normal, tri[:, 0])
        self.dual_offsets = (np.einsum("ij,ij->i", du, tri[:, 0]), np.einsum("ij,ij->i", dv, tri[:, 0]))
        self.ray_chunk = max(256, RAY_CHUNK_ELEMENTS // len(tri))
        self.kd = scene.face_kd[scene.triangle_face]
        self.ke = scene.face_ke[scene.triangle_face]
        self.offset = RAY_OFFSET * scene.diagonal
        power = self.area * self.ke.sum(1)
        if not power.sum() > 0:
            raise ValueError(f"{scene.path}: nothing emits")
        self.emitters = np.flatnonzero(power > 0)
        self.emitter_cdf = np.cumsum(power[self.emitters]) / power.sum()
        # Next-event estimation's density per unit area on each triangle (0 off the emitters).
        self.light_density = power / power.sum() / self.area

    def _planes_hit(self, origins, directions):
        """Per ray and triangle: distance along the ray to its plane (in units of |d|), whether the
        ray crosses the triangle there ahead of its origin, and d.n; each (rays, triangles)."""
        ox, oy, oz = (origins[:, c, None] for c in range(3))
        dx, dy, dz = (directions[:, c, None] for c in range(3))
        n, du, dv = self.normal, self.dual_u, self.dual_v
        facing = dx * n[:, 0] + dy * n[:, 1] + dz * n[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (self.plane_offset - (ox * n[:, 0] + oy * n[:, 1] + oz * n[:, 2])) / facing
        px, py, pz = ox + t * dx, oy + t * dy, oz + t * dz
        u = px * du[:, 0] + py * du[:, 1] + pz * du[:, 2] - self.dual_offsets[0]
        v = px * dv[:, 0] + py * dv[:, 1] + pz * dv[:, 2] - self.dual_offsets[1]
        inside = (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        return t, inside, facing

    def closest_hit(self, origins, directions):
        """Distance, triangle (-1: none) and whether the front side was hit, for unit directions."""
        count = len(origins)
        distance, triangle, front = np.full(count, np.inf), np.full(count, -1), np.zeros(count, bool)
        for start in range(0, count, self.ray_chunk):
            part = slice(start, start + self.ray_chunk)
            t, inside, facing = self._planes_hit(origins[part], directions[part])
            t = np.where(inside, t, np.inf)
            nearest = np.argmin(t, axis=1)
            rows = np.arange(len(nearest))
            hit = np.isfinite(t[rows, nearest])
            distance[part] = t[rows, nearest]
            triangle[part] = np.where(hit, nearest, -1)
            front[part] = hit & (facing[rows, nearest] < 0)
        return distance, triangle, front

    def unoccluded(self, origins, targets):
        """Whether nothing lies on each segment from origin to target."""
        result = np.empty(len(origins), bool)
        for start in range(0, len(origins), self.ray_chunk):
            part = slice(start, start + self.ray_chunk)
            t, inside, _ = self._planes_hit(origins[part], targets[part] - origins[part])
            result[part] = ~np.any(inside & (t < 1), axis=1)
        return result

    def _emission_weight(self, cos_here, cos_there, distance_squared, triangle):
        """Irradiance per unit Ke, balance-heuristic share, of one emitter sample: cos/(pi (p_light + p_cos))."""
        with np.errstate(divide="ignore", invalid="ignore"):
            light_pdf = self.light_density[triangle] * distance_squared / cos_there
        return cos_here / (np.pi * light_pdf + cos_here)

    def _next_event(self, x, n, rng):
        """Balance-weighted irradiance from an emitter point sampled by area, (rays, 3)."""
        pick = self.emitters[np.minimum(np.searchsorted(self.emitter_cdf, rng.random(len(x)), side="right"),
                                        len(self.emitters) - 1)]
        y = triangle_points(self.scene.triangles[pick], rng)
        w = y - x
        r2 = np.einsum("ij,ij->i", w, w)
        w = w / np.sqrt(r2)[:, None]
        cos_here = np.einsum("ij,ij->i", w, n)
        cos_there = -np.einsum("ij,ij->i", w, self.normal[pick])
        lit = np.flatnonzero((cos_here > 0) & (cos_there > 0))
        lit = lit[self.unoccluded(x[lit] + self.offset * n[lit], y[lit] + self.offset * self.normal[pick[lit]])]
        result = np.zeros_like(x)
        result[lit] = self.ke[pick[lit]] * self._emission_weight(cos_here[lit], cos_there[lit], r2[lit],
                                                                 pick[lit])[:, None]
        return result

    def radiosity(self, x, n, kd, ke, rng):
        """One-path estimates of B and of its direct part at points x (unit normals n, their Kd, Ke)."""
        total, direct = ke.astype(float).copy(), ke.astype(float).copy()
        throughput = kd.astype(float).copy()
        alive = np.flatnonzero(throughput.max(1) > 0)
        x, n, throughput = x[alive], n[alive], throughput[alive]
        first = True
        while alive.size:
            gathered = throughput * self._next_event(x, n, rng)
            origins = x + self.offset * n
            d = cosine_directions(n, rng)
            distance, triangle, front = self.closest_hit(origins, d)
            k = triangle[front]
            cos_here = np.einsum("ij,ij->i", d[front], n[front])
            cos_there = -np.einsum("ij,ij->i", d[front], self.normal[k])
            gathered[front] += throughput[front] * self.ke[k] * self._emission_weight(
                cos_here, cos_there, distance[front] ** 2, k)[:, None]
            total[alive] += gathered
            if first:
                direct[alive] += gathered
                first = False
                if self.direct_only:
                    break
            x = origins[front] + distance[front, None] * d[front]
            n, alive = self.normal[k], alive[front]
            throughput = throughput[front] * self.kd[k]
            largest = throughput.max(1)
            low = largest < self.roulette_throughput
            survive = ~low | (rng.random(len(largest)) * self.roulette_throughput < largest)
            throughput[low & survive] *= (self.roulette_throughput / largest[low & survive])[:, None]
            x, n, throughput, alive = x[survive], n[survive], throughput[survive], alive[survive]
        return total, direct

    def locate(self, points, normals):
        """The face each point lies on, facing along its normal (-1: none)."""
        tolerance = ON_SURFACE * self.scene.diagonal
        edge = tolerance / np.sqrt(self.area)[None, :]
        face = np.full(len(points), -1)
        for start in range(0, len(points), self.ray_chunk):
            part = slice(start, start + self.ray_chunk)
            relative = points[part, None, :] - self.scene.triangles[None, :, 0]
            height = np.einsum("ptj,tj->pt", relative, self.normal)
            u = np.einsum("ptj,tj->pt", relative, self.dual_u)
            v = np.einsum("ptj,tj->pt", relative, self.dual_v)
            on = ((np.abs(height) <= tolerance) & (np.einsum("pj,tj->pt", normals[part], self.normal) > 0.999)
                  & (u >= -edge) & (v >= -edge) & (u + v <= 1 + edge))
            face[part] = np.where(on.any(1), self.scene.triangle_face[np.argmax(on, axis=1)], -1)
        return face


ESTIMATES = ("B", "B_se", "direct", "direct_se")


def _sums(total, direct, counts, emitted):
    """Sums and sums of squares of consecutive runs of `counts` one-path estimates less their items'
    exact Ke (so that a constant estimate has exactly no variance): (4, items, 3)."""
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)
    total, direct = total - emitted, direct - emitted
    return np.stack([np.add.reduceat(v, starts, axis=0) for v in (total, total ** 2, direct, direct ** 2)])


def _estimates(sums, counts, emitted):
    """Means and standard errors from _sums, keyed by ESTIMATES."""
    n = np.asarray(counts, float)[:, None]
    out = {}
    for key, (total, squares) in (("B", sums[:2]), ("direct", sums[2:])):
        mean = total / n
        variance = np.maximum(squares / n - mean ** 2, 0.0) * n / np.maximum(n - 1, 1)
        out[key], out[key + "_se"] = emitted + mean, np.sqrt(variance / n)
    return out


def face_means(tracer, samples, seed, faces=None, stream=0, batch=20000, progress=None):
    """Mean B and direct B over each face, with standard errors: (faces, 3) arrays keyed by ESTIMATES.

    samples: paths per face, one number or one per face; faces: which to trace (others stay NaN).
    """
    scene = tracer.scene
    count = len(scene.face_area)
    samples = np.broadcast_to(np.asarray(samples, int), (count,))
    faces = range(count) if faces is None else faces
    results = {key: np.full((count, 3), np.nan) for key in ESTIMATES}
    results["samples"] = np.zeros(count, int)
    for done, face in enumerate(faces, 1):
        rng = np.random.default_rng([seed, stream, face])
        triangles = np.flatnonzero(scene.triangle_face == face)
        cdf = np.cumsum(tracer.area[triangles]) / tracer.area[triangles].sum()
        sums = np.zeros((4, 1, 3))
        for start in range(0, samples[face], batch):
            size = min(batch, samples[face] - start)
            pick = triangles[np.minimum(np.searchsorted(cdf, rng.random(size), side="right"), len(triangles) - 1)]
            x = triangle_points(scene.triangles[pick], rng)
            ke = np.tile(scene.face_ke[face], (size, 1))
            total, direct = tracer.radiosity(x, tracer.normal[pick], np.tile(scene.face_kd[face], (size, 1)), ke, rng)
            sums += _sums(total, direct, [size], ke)
        for key, value in _estimates(sums, [samples[face]], scene.face_ke[face][None]).items():
            results[key][face] = value[0]
        results["samples"][face] = samples[face]
        if progress:
            progress(done, len(faces))
    return results


def samples_for_target(pilot, pilot_samples, target, most):
    """Paths per item that bring every channel's relative standard error to `target`, judged from a pilot."""
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(pilot["B"] > 0, pilot["B_se"] / pilot["B"], 0.0).max(1)
    return np.clip(np.ceil(pilot_samples * (relative / target) ** 2), pilot_samples, most).astype(int)


def object_means(scene, faces):
    """Area-weighted means of face means per object name, with their standard errors."""
    objects = {}
    for index, name in enumerate(scene.object_names):
        members = np.flatnonzero(scene.face_object == index)
        weight = (scene.face_area[members] / scene.face_area[members].sum())[:, None]
        objects[name] = {"area": float(scene.face_area[members].sum())}
        for key in ("B", "direct"):
            objects[name][key] = (weight * faces[key][members]).sum(0)
            objects[name][key + "_se"] = np.sqrt((weight ** 2 * faces[key + "_se"][members] ** 2).sum(0))
    return objects


def point_radiosity(tracer, points, normals, samples, seed, stream=0, first_index=0, batch=20000, progress=None):
    """B and direct B at points, with standard errors, keyed by ESTIMATES; "face" is each point's face.

    samples: paths per point, one number or one per point. A point on no face (facing along its
    normal) gets 0. Random streams are keyed by first_index + the point's index, so that a list
    traced in parts gives what it gives whole, where the parts start where batches start.
    """
    scene = tracer.scene
    normals = normals / np.linalg.norm(normals, axis=1)[:, None]
    face = tracer.locate(points, normals)
    samples = np.broadcast_to(np.asarray(samples, int), (len(points),))
    out = {key: np.zeros((len(points), 3)) for key in ESTIMATES}
    located = np.flatnonzero(face >= 0)
    groups = np.split(located, np.flatnonzero(np.diff(np.cumsum(samples[located]) // batch)) + 1)
    done = 0
    for group in (g for g in groups if len(g)):
        rng = np.random.default_rng([seed, stream, first_index + int(group[0])])
        rows = np.repeat(group, samples[group])
        ke = scene.face_ke[face[rows]]
        total, direct = tracer.radiosity(points[rows], normals[rows], scene.face_kd[face[rows]], ke, rng)
        sums = _sums(total, direct, samples[group], ke)
        for key, value in _estimates(sums, samples[group], scene.face_ke[face[group]]).items():
            out[key][group] = value
        done += len(group)
        if progress:
            progress(done, len(located))
    out["face"] = face
    out["samples"] = np.where(face >= 0, samples, 0)
    return out


def receiver_grid(scene, receiver, n):
    """Cell centres of an n x n grid over a planar object, the study's definition (study/receiver_grid.cpp).

    u runs from the object's first face's first corner to its second, v = normal x u; the grid spans
    the object's corners' extent along u and v; cell (i, j) has its centre at
    origin + (i + 0.5)/n u_axis + (j + 0.5)/n v_axis, listed j-major (j outer, i inner).
    """
    members = np.flatnonzero(scene.face_object == scene.object_index(receiver))
    first = scene.face_corners[members[0]]
    normal = newell_vector(first)
    normal /= np.linalg.norm(normal)
    u = (first[1] - first[0]) / np.linalg.norm(first[1] - first[0])
    v = np.cross(normal, u)
    corners = np.concatenate([scene.face_corners[m] for m in members]) - first[0]
    along_u, along_v = corners @ u, corners @ v
    origin = first[0] + along_u.min() * u + along_v.min() * v
    u_axis, v_axis = (along_u.max() - along_u.min()) * u, (along_v.max() - along_v.min()) * v
    j, i = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    i, j = i.ravel(), j.ravel()
    points = origin + ((i + 0.5) / n)[:, None] * u_axis + ((j + 0.5) / n)[:, None] * v_axis
    return {"receiver": receiver, "n": n, "origin": origin, "u_axis": u_axis, "v_axis": v_axis,
            "normal": normal, "i": i, "j": j, "points": points}


def _report(what):
    started = time.time()

    def report(done, total):
        print(f"{what}: {done}/{total} ({time.time() - started:.0f} s)", file=sys.stderr, flush=True)
    return report


def _json(document):
    """JSON with each list of numbers on one line."""
    text = json.dumps(document, indent=1)
    return re.sub(r"\[\s+([-+.\deE,\s]*?)\s+\]", lambda m: "[" + ", ".join(m.group(1).split()).replace(",,", ",") + "]",
                  text) + "\n"


def _listed(values):
    return [float(f"{v + 0.0:.10g}") for v in values]  # + 0.0: no "-0.0"


def _traced(run, args, progress):
    """run(samples, stream, progress) at --samples, or, given --target-error, a pilot at --samples
    (stream 1) that sets each item's paths for the reported run (stream 0)."""
    if args.target_error is None:
        return run(args.samples, 0, progress)
    pilot = run(args.samples, 1, None)
    return run(samples_for_target(pilot, args.samples, args.target_error, args.max_samples), 0, progress)


def _faces_document(scene, tracer, args, settings):
    faces = _traced(lambda samples, stream, progress: face_means(tracer, samples, args.seed, stream=stream,
                                                                 progress=progress), args, _report("faces"))
    objects = object_means(scene, faces)
    return {
        **settings,
        "quantity": "radiosity B = Ke + Kd H and its direct part Ke + Kd H_emitted: means over uniform "
                    "points of each face (OBJ f line) and area-weighted means per object; *_se: standard errors",
        "faces": [{"face": f, "object": scene.object_names[scene.face_object[f]],
                   "material": scene.material_names[scene.face_material[f]], "obj_line": int(scene.face_line[f]),
                   "area": float(scene.face_area[f]), "samples": int(faces["samples"][f]),
                   **{key: _listed(faces[key][f]) for key in ESTIMATES}}
                  for f in range(len(scene.face_area))],
        "objects": {name: {"area": o["area"], **{key: _listed(o[key]) for key in ESTIMATES}}
                    for name, o in objects.items()},
    }


def _write_points(tracer, args, points, normals, labels, label_header, with_direct):
    """Traces POINT_BLOCK points at a time (pilot and all) and appends their rows, so that --resume
    can keep the finished blocks of an interrupted run: the rows are the same either way."""
    header = label_header + ["r", "g", "b", "r_se", "g_se", "b_se"]
    if with_direct:
        header += ["direct_r", "direct_g", "direct_b", "direct_r_se", "direct_g_se", "direct_b_se"]
    header.append("samples")
    kept = []
    if args.resume and os.path.exists(args.output):
        with open(args.output, newline="") as f:
            rows = list(csv.reader(f))
        if rows and rows[0] == header:
            kept = [r for r in rows[1:] if len(r) == len(header)]
            kept = kept[:len(kept) // POINT_BLOCK * POINT_BLOCK]
    progress = _report("points")
    with open(args.output, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerows([header] + kept)
        for start in range(len(kept), len(points), POINT_BLOCK):
            block = slice(start, start + POINT_BLOCK)
            result = _traced(lambda samples, stream, _: point_radiosity(
                tracer, points[block], normals[block], samples, args.seed, stream=stream, first_index=start),
                args, None)
            blocks = [result["B"], result["B_se"]] + ([result["direct"], result["direct_se"]] if with_direct else [])
            for row in range(len(result["face"])):
                writer.writerow(labels[start + row] + [f"{v:.7g}" for b in blocks for v in b[row]]
                                + [int(result["samples"][row])])
            f.flush()
            progress(min(start + POINT_BLOCK, len(points)), len(points))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    for name, help_text in (("faces", "per face and per object mean radiosity, as JSON"),
                            ("points", "radiosity at the points of an x,y,z,nx,ny,nz CSV, as CSV"),
                            ("grid", "radiosity at the cell centres of a planar receiver's grid, as CSV "
                                     "(i,j,r,g,b,...) and the grid's definition beside it as JSON")):
        command = commands.add_parser(name, help=help_text)
        command.add_argument("scene")
        if name == "points":
            command.add_argument("probes")
        if name == "grid":
            command.add_argument("--receiver", default="floor")
            command.add_argument("--n", type=int, default=64)
        command.add_argument("--samples", type=int, required=True,
                             help="paths per face or point (the pilot's, with --target-error)")
        command.add_argument("--target-error", type=float,
                             help="relative standard error to reach on every channel, paths set per item by a pilot")
        command.add_argument("--max-samples", type=int, default=10 ** 7, help="cap on paths per item")
        command.add_argument("--seed", type=int, default=1)
        command.add_argument("--roulette-throughput", type=float, default=0.1)
        command.add_argument("-o", "--output", required=True)
        if name != "faces":
            command.add_argument("--resume", action="store_true",
                                 help="keep the finished rows of an interrupted run's output and trace the rest")
    args = parser.parse_args(argv)
    scene = load_obj(args.scene)
    tracer = PathTracer(scene, args.roulette_throughput)
    started = time.time()
    command = [word for word in sys.argv[1:] if word != "--resume"]
    settings = {"command": shlex.join(["python3", os.path.relpath(sys.argv[0])] + command),
                "scene": args.scene, "seed": args.seed, "samples": args.samples, "target_error": args.target_error,
                "max_samples": args.max_samples, "roulette_throughput": args.roulette_throughput}
    if args.command == "faces":
        document = _faces_document(scene, tracer, args, settings)
        document["seconds"] = round(time.time() - started, 1)
        with open(args.output, "w") as f:
            f.write(_json(document))
    elif args.command == "points":
        with open(args.probes) as f:
            rows = [r for r in csv.reader(f)][1:]
        values = np.array([[float(x) for x in r[:6]] for r in rows if r]).reshape(-1, 6)
        located = tracer.locate(values[:, :3], values[:, 3:] / np.linalg.norm(values[:, 3:], axis=1)[:, None])
        if np.any(located < 0):
            raise SystemExit(f"{args.probes}: point {int(np.argmin(located)) + 1} lies on no face "
                             "facing along its normal")
        labels = [[f"{v:.9g}" for v in row[:3]] for row in values]
        _write_points(tracer, args, values[:, :3], values[:, 3:], labels, ["x", "y", "z"], True)
    else:
        grid = receiver_grid(scene, args.receiver, args.n)
        labels = [[str(i), str(j)] for i, j in zip(grid["i"], grid["j"])]
        _write_points(tracer, args, grid["points"], np.tile(grid["normal"], (len(grid["points"]), 1)), labels,
                      ["i", "j"], False)
        with open(os.path.splitext(args.output)[0] + ".json", "w") as f:
            f.write(_json({
                **settings, "receiver": grid["receiver"], "n": grid["n"],
                **{key: _listed(grid[key]) for key in ("origin", "u_axis", "v_axis", "normal")},
                "cell_centre": "origin + (i + 0.5)/n u_axis + (j + 0.5)/n v_axis, rows j-major; "
                               "cells whose centre lies on no face of the receiver are 0",
                "columns": "i, j: the cell; r, g, b: radiosity B at its centre; *_se: standard errors; "
                           "samples: paths traced"}))


if __name__ == "__main__":
    main()
