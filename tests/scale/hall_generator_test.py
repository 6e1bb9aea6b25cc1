"""examples/hall/generate_hall.py: the same seed writes the same bytes and another seed other bytes,
the triangle count is within 10% of the one asked for, every object is closed and wound outward
(the shell inward), furniture stands on the floor and books on shelf boards, all checked from the
OBJ's own numbers; and a 1k-triangle hall bakes, with finite values in its mesh and probes."""
import json
import os
import subprocess
import sys
import tempfile
import unittest
from collections import defaultdict

import numpy as np

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
GENERATOR = os.path.join(SOURCE, "examples", "hall", "generate_hall.py")
sys.path.insert(0, os.path.join(SOURCE, "tests", "outputs"))
import bake_geometry as geo  # noqa: E402

SHELL = {"floor", "ceiling", "wall_x0", "wall_x1", "wall_z0", "wall_z1"}
FURNITURE_PREFIXES = ("table_", "chair_", "shelf_", "books_")
HEIGHT_TOLERANCE = 1e-6


def generate(triangles, seed, directory):
    subprocess.run([sys.executable, GENERATOR, "--triangles", str(triangles), "--seed", str(seed), "-o", directory],
                   check=True, capture_output=True, timeout=600)
    return os.path.join(directory, "hall.obj")


def read_obj(path):
    """(vertices (N,3), {object: triangles (M,3) of vertex indices}); fails on a face that is not a triangle."""
    vertices, faces, current = [], defaultdict(list), None
    with open(path, encoding="ascii") as f:
        for line in f:
            words = line.split()
            if not words:
                continue
            if words[0] == "v":
                vertices.append([float(w) for w in words[1:4]])
            elif words[0] == "o":
                current = words[1]
            elif words[0] == "f":
                if len(words) != 4:
                    raise AssertionError(f"{path}: not a triangle: {line.strip()}")
                faces[current].append([int(w.split("/")[0]) - 1 for w in words[1:]])
    return np.array(vertices), {name: np.array(tris) for name, tris in faces.items()}


def signed_volume(vertices, triangles):
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def upward_faces(vertices, triangles):
    """Triangles whose normal is +y: (height, x range, z range) of each."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    up = (normals[:, 1] > 0) & (np.abs(normals[:, 0]) < 1e-12) & (np.abs(normals[:, 2]) < 1e-12)
    corners = np.stack([a[up], b[up], c[up]], axis=1)
    return [(tri[0, 1], (tri[:, 0].min(), tri[:, 0].max()), (tri[:, 2].min(), tri[:, 2].max())) for tri in corners]


class HallGeneratorTest(unittest.TestCase):
    def setUp(self):
        self.work = tempfile.TemporaryDirectory(prefix="penumbra_hall_")

    def tearDown(self):
        self.work.cleanup()

    def folder(self, name):
        return os.path.join(self.work.name, name)

    def test_same_seed_same_bytes_other_seed_other_bytes(self):
        first = generate(3000, 7, self.folder("a"))
        again = generate(3000, 7, self.folder("b"))
        other = generate(3000, 8, self.folder("c"))
        for name in ("hall.obj", "hall.mtl"):
            with open(os.path.join(self.folder("a"), name), "rb") as f, open(os.path.join(self.folder("b"), name), "rb") as g:
                self.assertEqual(f.read(), g.read(), name)
        with open(first, "rb") as f, open(other, "rb") as g:
            self.assertNotEqual(f.read(), g.read())
        self.assertTrue(os.path.exists(again))

    def test_triangle_count_within_ten_percent(self):
        for triangles in (1000, 10000, 100000):
            with self.subTest(triangles=triangles):
                _, objects = read_obj(generate(triangles, 1, self.folder(str(triangles))))
                count = sum(len(t) for t in objects.values())
                self.assertLessEqual(abs(count - triangles), 0.1 * triangles, count)

    def test_objects_closed_outward_and_standing(self):
        vertices, objects = read_obj(generate(10000, 3, self.folder("hall")))
        kinds = {prefix: 0 for prefix in FURNITURE_PREFIXES + ("light_",)}
        for name, triangles in objects.items():
            for prefix in kinds:
                kinds[prefix] += name.startswith(prefix)
        for prefix, count in kinds.items():
            self.assertGreater(count, 0, f"no {prefix}* object")
        self.assertEqual(SHELL, SHELL & set(objects))
        # Closed with one winding: every directed edge is met once, in the opposite direction.
        for name, triangles in list(objects.items()):
            with self.subTest(closed=name):
                edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
                forward = {tuple(e) for e in edges.tolist()}
                self.assertEqual(len(forward), len(edges), "an edge is used twice in one direction")
                if name not in SHELL:
                    self.assertEqual(forward, {(b, a) for a, b in forward}, "an edge without its opposite")
                    self.assertGreater(signed_volume(vertices, triangles), 0, "wound inward")
        shell = np.concatenate([objects[name] for name in sorted(SHELL)])
        shell_edges = {tuple(e) for e in np.concatenate([shell[:, [0, 1]], shell[:, [1, 2]], shell[:, [2, 0]]]).tolist()}
        self.assertEqual(shell_edges, {(b, a) for a, b in shell_edges}, "the shell is not closed")
        self.assertLess(signed_volume(vertices, shell), 0, "the shell faces out")

        floor_height = vertices[objects["floor"]].reshape(-1, 3)[:, 1]
        self.assertTrue(np.all(floor_height == floor_height[0]))
        boards = [face for name, triangles in objects.items() if name.startswith("shelf_")
                  for face in upward_faces(vertices, triangles)]
        for name, triangles in objects.items():
            if not name.startswith(FURNITURE_PREFIXES):
                continue
            with self.subTest(standing=name):
                points = vertices[np.unique(triangles)]
                lowest = points[:, 1].min()
                footprint = points[np.abs(points[:, 1] - lowest) <= HEIGHT_TOLERANCE]
                if abs(lowest - floor_height[0]) <= HEIGHT_TOLERANCE:
                    continue
                self.assertTrue(name.startswith("books_"), f"{name} floats at y = {lowest}")
                on_board = any(abs(lowest - height) <= HEIGHT_TOLERANCE and
                               np.all((footprint[:, 0] >= xs[0] - HEIGHT_TOLERANCE) & (footprint[:, 0] <= xs[1] + HEIGHT_TOLERANCE) &
                                      (footprint[:, 2] >= zs[0] - HEIGHT_TOLERANCE) & (footprint[:, 2] <= zs[1] + HEIGHT_TOLERANCE))
                               for height, xs, zs in boards)
                self.assertTrue(on_board, f"{name}'s lowest vertices (y = {lowest}) are on no shelf board")

    def test_a_1k_hall_bakes(self):
        obj = generate(1000, 1, self.folder("hall"))
        probes = os.path.join(self.work.name, "probes.csv")
        # On the floor in a corner, on a wall above the shelves, on the ceiling beside a light.
        geo.write_probe_points(probes, [(0.8, 0.0, 0.8), (0.0, 2.8, 1.0), (0.8, 3.2, 0.8)],
                               [(0, 1, 0), (1, 0, 0), (0, -1, 0)])
        out = self.folder("bake")
        # Unsubdivided (about 4 s): a bake at the defaults takes minutes here (docs/results.md, "Scale").
        geo.bake(obj, out, "--min-area", "1e9", "--samples", "4", "--probe", probes)
        for name in ("stats.json", "mesh.ply", "probe.csv"):
            self.assertTrue(os.path.isfile(os.path.join(out, name)), name)
        vertices, triangles = geo.read_binary_ply(os.path.join(out, "mesh.ply"))
        self.assertGreater(len(triangles), 0)
        for field in vertices.dtype.names:
            self.assertTrue(np.all(np.isfinite(vertices[field].astype(float))), field)
        _, radiosity = geo.read_probe_csv(os.path.join(out, "probe.csv"))
        self.assertEqual(radiosity.shape, (3, 3))
        self.assertTrue(np.all(np.isfinite(radiosity)) and np.all(radiosity > 0), radiosity)
        with open(os.path.join(out, "stats.json")) as f:
            stats = json.load(f)
        _, objects = read_obj(obj)
        self.assertEqual(stats["patches"], sum(len(t) for t in objects.values()))


if __name__ == "__main__":
    unittest.main()
