"""The reference path tracer against exact values: closed boxes, exact form factors, OBJ conventions.

Every check asserts agreement within 4 standard errors of the estimate and within a stated absolute
tolerance. The exact values come from examples/README.md and the form factor literature (Howell's
catalogue, Lambert's contour formula), not from the tracer.
"""

import csv
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
SOURCE = pathlib.Path(os.environ.get("PENUMBRA_SOURCE_DIR", HERE.parents[1]))
sys.path.insert(0, str(HERE))
import path_tracer as pt  # noqa: E402

F_PARALLEL_UNIT_SQUARES = 0.199824895698  # M1: parallel, directly opposed, distance 1
F_PERPENDICULAR_UNIT_SQUARES = 0.200043776075  # M2: sharing an edge
F_POINT_TO_SQUARE_AT_1 = 0.2394564705  # point to a coaxial parallel unit square at height 1
F_CORNELL_LIGHT_TO_FLOOR_UNOCCLUDED = 0.2415362002
F_CORNELL_LIGHT_TO_FLOOR = 0.123153  # with the blocks in the way; Monte Carlo, 4e7 samples
F_CORNELL_LIGHT_TO_FLOOR_SE = 0.00002
SIGMAS = 4


def example(name):
    return pt.load_obj(str(SOURCE / "examples" / name / f"{name}.obj"))


def write_scene(folder, obj, mtl):
    (pathlib.Path(folder) / "scene.mtl").write_text(mtl)
    path = pathlib.Path(folder) / "scene.obj"
    path.write_text("mtllib scene.mtl\n" + obj)
    return pt.load_obj(str(path))


def cube_face_means_by_collocation(n, reflectance):
    """Face means of the unit cube lit by its top (Ke 1), by a radiosity solve of its own: n x n
    squares per face, each receiving at its centre by Lambert's point-to-polygon formula."""
    frames = [((0, 1, 0), (1, 0, 0), (0, 0, 1), (0, -1, 0)), ((0, 0, 0), (1, 0, 0), (0, 0, 1), (0, 1, 0)),
              ((0, 0, 0), (0, 1, 0), (0, 0, 1), (1, 0, 0)), ((1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0)),
              ((0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)), ((0, 0, 1), (1, 0, 0), (0, 1, 0), (0, 0, -1))]
    steps = np.arange(n) / n
    squares, normals, face = [], [], []
    for index, (origin, a, b, normal) in enumerate(np.array(frames, float)):
        for s in steps:
            for t in steps:
                corner = origin + s * a + t * b
                squares.append([corner, corner + a / n, corner + (a + b) / n, corner + b / n])
                normals.append(normal)
                face.append(index)
    squares, normals, face = np.array(squares), np.array(normals), np.array(face)
    centres = squares.mean(1)
    form_factors = np.zeros((len(squares), len(squares)))
    for k in range(4):
        r1 = squares[None, :, k] - centres[:, None]
        r2 = squares[None, :, (k + 1) % 4] - centres[:, None]
        cross = np.cross(r1, r2)
        length = np.linalg.norm(cross, axis=2)
        angle = np.arctan2(length, np.einsum("ijk,ijk->ij", r1, r2))
        form_factors += angle * np.einsum("ik,ijk->ij", normals, cross) / np.where(length > 0, length, 1)
    form_factors = np.abs(form_factors) / (2 * np.pi) * (face[:, None] != face[None, :])
    emission = (face == 0).astype(float)
    radiosity = np.linalg.solve(np.eye(len(squares)) - reflectance * form_factors, emission)
    return np.array([radiosity[face == f].mean() for f in range(6)]), form_factors.sum(1)


class Agreement(unittest.TestCase):
    def assert_agrees(self, estimate, standard_error, exact, tolerance, what):
        estimate, standard_error, exact = (np.broadcast_to(np.asarray(a, float), np.shape(estimate))
                                           for a in (estimate, standard_error, exact))
        error = np.abs(estimate - exact)
        self.assertTrue(np.all(error <= SIGMAS * standard_error),
                        f"{what}: {estimate} vs exact {exact}: more than {SIGMAS} standard errors {standard_error}")
        self.assertTrue(np.all(error <= tolerance), f"{what}: {estimate} vs exact {exact}: beyond {tolerance}")


class ClosedBoxes(Agreement):
    def test_furnace_box_every_face_is_emission_over_one_minus_reflectance(self):
        scene = example("furnace_box")  # Kd 0.9, Ke 1 everywhere: B = 1 / (1 - 0.9) = 10
        faces = pt.face_means(pt.PathTracer(scene), 2500, seed=3)
        for f, name in enumerate(scene.object_names):
            self.assert_agrees(faces["B"][f], faces["B_se"][f], 10.0, 0.1, name)
            # Closed box: the irradiance from emitters is Ke times the form factors' sum, 1.
            self.assert_agrees(faces["direct"][f], faces["direct_se"][f], 1 + 0.9 * 1.0, 0.02, name + " direct")

    def test_furnace_box_at_points_near_an_edge_and_a_corner(self):
        scene = example("furnace_box")
        points = np.array([[0.5, 0.0, 0.5], [0.5, 0.001, 0.0], [0.999, 0.998, 1.0]])
        normals = np.array([[0, 1, 0], [0, 0, 1], [0, 0, -1]], float)
        result = pt.point_radiosity(pt.PathTracer(scene), points, normals, 4000, seed=4)
        self.assertEqual(list(result["face"]), [1, 4, 5])
        self.assert_agrees(result["B"], result["B_se"], 10.0, 0.15, "points")

    def test_cube_lit_from_its_top(self):
        scene = example("cube_top_emitter")  # Kd 0.5 everywhere, only the top emits Ke 1
        faces = pt.face_means(pt.PathTracer(scene), 30000, seed=5)
        top, bottom, sides = 0, 1, [2, 3, 4, 5]
        # Direct light is exact: the top's Ke, or 0.5 times the face-to-face form factor.
        self.assertTrue(np.all(faces["direct"][top] == 1.0) and np.all(faces["direct_se"][top] == 0))
        self.assert_agrees(faces["direct"][bottom], faces["direct_se"][bottom], 0.5 * F_PARALLEL_UNIT_SQUARES,
                           0.002, "bottom direct")
        for f in sides:
            self.assert_agrees(faces["direct"][f], faces["direct_se"][f], 0.5 * F_PERPENDICULAR_UNIT_SQUARES,
                               0.004, f"side {f} direct")
        # Energy: in a closed box all exitance lands again, so sum(A B) = sum(A Ke) / (1 - Kd) = 2.
        # (The six-patch solution, B_top 1.0909091 etc., assumes uniform faces: it is not their mean.)
        total = (scene.face_area[:, None] * faces["B"]).sum(0)
        total_se = np.sqrt((scene.face_area[:, None] ** 2 * faces["B_se"] ** 2).sum(0))
        self.assert_agrees(total, total_se, 2.0, 0.02, "sum of A B")
        # Against a fine radiosity solve (its discretisation error at 12 x 12 per face is ~0.3%).
        collocation, closure = cube_face_means_by_collocation(12, 0.5)
        self.assertTrue(np.allclose(closure, 1, atol=1e-12), "each receiver sees the whole closed cube")
        for f, name in enumerate(scene.object_names):
            self.assert_agrees(faces["B"][f], faces["B_se"][f], collocation[f], 0.01 * collocation[f], name)


class DirectLight(Agreement):
    def test_m1_parallel_unit_squares(self):
        scene = example("m1")  # receiver Kd 0.5; the emitter has Kd 0, so direct light is all there is
        faces = pt.face_means(pt.PathTracer(scene), 20000, seed=6)
        self.assert_agrees(faces["B"][0], faces["B_se"][0], 0.5 * F_PARALLEL_UNIT_SQUARES, 0.0015, "receiver")
        self.assertTrue(np.all(faces["B"][1] == 1.0), "the emitter reflects nothing")
        centre = pt.point_radiosity(pt.PathTracer(scene), np.array([[0.5, 0, 0.5]]), np.array([[0.0, 1, 0]]),
                                    20000, seed=7)
        self.assert_agrees(centre["B"][0], centre["B_se"][0], 0.5 * F_POINT_TO_SQUARE_AT_1, 0.0015, "centre")

    def test_cornell_floor_direct_light_through_the_blocks(self):
        scene = example("cornell")
        floor, light = scene.object_index("floor"), scene.object_index("light")
        kd = scene.face_kd[np.flatnonzero(scene.face_object == floor)[0]]
        ke = scene.face_ke[np.flatnonzero(scene.face_object == light)[0]]
        floor_area, light_area = (552.8 + 549.6) / 2 * 559.2, 130.0 * 105.0  # a trapezoid and a rectangle
        self.assertAlmostEqual(scene.face_area[floor], floor_area, places=6)
        faces = pt.face_means(pt.PathTracer(scene, direct_only=True), 60000, seed=8, faces=[floor])
        # The floor's mean irradiance is the light's power times F(light -> floor), over the floor's area.
        exact = kd * ke * light_area / floor_area * F_CORNELL_LIGHT_TO_FLOOR
        se = np.hypot(faces["direct_se"][floor], exact * F_CORNELL_LIGHT_TO_FLOOR_SE / F_CORNELL_LIGHT_TO_FLOOR)
        self.assert_agrees(faces["direct"][floor], se, exact, 0.01 * exact, "floor direct")

    def test_cornell_floor_under_the_light_alone(self):
        with tempfile.TemporaryDirectory() as folder:
            scene = write_scene(folder, """o floor
v 552.8 0 0
v 0 0 0
v 0 0 559.2
v 549.6 0 559.2
usemtl white
f 1 2 3 4
o light
v 343 548.8 227
v 343 548.8 332
v 213 548.8 332
v 213 548.8 227
usemtl light
f 5 6 7 8
""", "newmtl white\nKd 0.5\nnewmtl light\nKe 1 2 3\n")
        faces = pt.face_means(pt.PathTracer(scene), 20000, seed=9, faces=[0])
        floor_area, light_area = (552.8 + 549.6) / 2 * 559.2, 130.0 * 105.0
        exact = 0.5 * np.array([1, 2, 3]) * light_area / floor_area * F_CORNELL_LIGHT_TO_FLOOR_UNOCCLUDED
        self.assert_agrees(faces["B"][0], faces["B_se"][0], exact, 0.01 * exact, "floor")


class SceneReading(Agreement):
    LIGHT = "o light\nv 0 1 0\nv 1 1 0\nv 1 1 1\nv 0 1 1\nusemtl light\nf -4 -3 -2 -1\n"
    MTL = "newmtl grey\nKd 0.5 0.5 0.5\nnewmtl light\nKd 0\nKe 1\n"

    def test_concave_polygon_is_covered_exactly(self):
        # An L of three unit squares facing up, as one hexagon, under a unit light facing down.
        with tempfile.TemporaryDirectory() as folder:
            scene = write_scene(folder, "g floor\nv 0 0 0\nv 0 0 2\nv 1 0 2\nv 1 0 1\nv 2 0 1\nv 2 0 0\n"
                                        "usemtl grey\nf 1 2 3 4 5 6\n" + self.LIGHT, self.MTL)
        self.assertEqual(scene.object_names, ["floor", "light"])
        self.assertAlmostEqual(scene.face_area[0], 3.0, places=12)
        tracer = pt.PathTracer(scene)
        x = pt.triangle_points(scene.triangles[scene.triangle_face == 0], np.random.default_rng(1))
        self.assertTrue(np.all(np.isclose(x[:, 1], 0)) and not np.any((x[:, 0] > 1) & (x[:, 2] > 1)))
        points = np.array([[0.5, 0, 0.5], [1.5, 0, 1.5]])
        self.assertEqual(list(tracer.locate(points, np.array([[0.0, 1, 0]] * 2))), [0, -1], "the notch is off the L")
        self.assertEqual(list(tracer.locate(points[:1], np.array([[0.0, -1, 0]]))), [-1], "the back is not a face")
        centre = pt.point_radiosity(tracer, points[:1], np.array([[0.0, 1, 0]]), 20000, seed=10)
        self.assert_agrees(centre["B"][0], centre["B_se"][0], 0.5 * F_POINT_TO_SQUARE_AT_1, 0.0015, "under the light")

    def test_faces_are_one_sided(self):
        # The floor faces up; the light is wound to face up too, so it lights nothing below it.
        floor = "o floor\nv 0 0 0\nv 0 0 1\nv 1 0 1\nv 1 0 0\nusemtl grey\nf 1 2 3 4\n"
        with tempfile.TemporaryDirectory() as folder:
            away = write_scene(folder, floor + self.LIGHT.replace("f -4 -3 -2 -1", "f -1 -2 -3 -4"), self.MTL)
            facing = write_scene(folder, floor + self.LIGHT, self.MTL)
            # A floor facing down, away from the light: its back receives and gives nothing.
            backwards = write_scene(folder, floor.replace("f 1 2 3 4", "f 4 3 2 1") + self.LIGHT, self.MTL)
        self.assertTrue(np.all(pt.face_means(pt.PathTracer(away), 2000, seed=11)["B"][0] == 0))
        self.assertTrue(np.all(pt.face_means(pt.PathTracer(backwards), 2000, seed=11)["B"][0] == 0))
        lit = pt.face_means(pt.PathTracer(facing), 20000, seed=11)
        self.assert_agrees(lit["B"][0], lit["B_se"][0], 0.5 * F_PARALLEL_UNIT_SQUARES, 0.0015, "facing floor")

    def test_same_seed_same_numbers(self):
        scene = example("m1")
        first, second = (pt.face_means(pt.PathTracer(scene), 500, seed=12)["B"] for _ in range(2))
        self.assertTrue(np.array_equal(first, second))
        self.assertFalse(np.array_equal(first, pt.face_means(pt.PathTracer(scene), 500, seed=13)["B"]))


class CommandLine(Agreement):
    def run_tracer(self, *args):
        result = subprocess.run([sys.executable, str(HERE / "path_tracer.py"), *args], capture_output=True,
                                text=True, timeout=600)
        self.assertEqual(result.returncode, 0, result.stderr)

    def test_points_csv(self):
        with tempfile.TemporaryDirectory() as folder:
            probes, out = os.path.join(folder, "probes.csv"), os.path.join(folder, "out.csv")
            with open(probes, "w") as f:
                f.write("x,y,z,nx,ny,nz\n0.5,0,0.5,0,1,0\n0.5,1,0.5,0,-1,0\n")
            self.run_tracer("points", str(SOURCE / "examples/m1/m1.obj"), probes, "--samples", "20000", "-o", out)
            with open(out) as f:
                rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), 2)
        self.assert_agrees(float(rows[0]["r"]), float(rows[0]["r_se"]), 0.5 * F_POINT_TO_SQUARE_AT_1, 0.0015,
                           "receiver centre")
        self.assertEqual(float(rows[0]["direct_g"]), float(rows[0]["g"]), "only direct light reaches the receiver")
        self.assertEqual([float(rows[1][c]) for c in "rgb"], [1.0, 1.0, 1.0], "the emitter's own Ke")

    def test_grid_of_the_cornell_floor(self):
        # The study's grid: u from the floor's first corner (552.8, 0, 0) to its second (0, 0, 0),
        # v = normal x u = +z, spanning the floor's corners.
        with tempfile.TemporaryDirectory() as folder:
            out = os.path.join(folder, "grid.csv")
            self.run_tracer("grid", str(SOURCE / "examples/cornell/cornell.obj"), "--receiver", "floor", "--n", "4",
                            "--samples", "200", "-o", out)
            with open(os.path.join(folder, "grid.json")) as f:
                grid = json.load(f)
            with open(out) as f:
                rows = list(csv.DictReader(f))
        self.assertEqual(grid["origin"], [552.8, 0, 0])
        self.assertEqual(grid["u_axis"], [-552.8, 0, 0])
        self.assertEqual(grid["v_axis"], [0, 0, 559.2])
        self.assertEqual(grid["normal"], [0, 1, 0])
        self.assertEqual([(int(r["i"]), int(r["j"])) for r in rows[:5]], [(0, 0), (1, 0), (2, 0), (3, 0), (0, 1)])
        self.assertTrue(all(float(r["r"]) > 0 for r in rows[:4]), "the front row is lit")

    def test_an_interrupted_grid_resumes_to_the_same_rows(self):
        with tempfile.TemporaryDirectory() as folder:
            whole, resumed = os.path.join(folder, "whole.csv"), os.path.join(folder, "resumed.csv")
            arguments = [str(SOURCE / "examples/cornell/cornell.obj"), "--n", "12", "--samples", "20",
                         "--target-error", "0.2", "--max-samples", "100"]
            self.run_tracer("grid", *arguments, "-o", whole)
            with open(whole) as f:
                lines = f.readlines()
            # As if stopped within the third block of 64 cells; a marked first row shows what was kept.
            marked = "0,0,7,7,7,0,0,0,1\n"
            cut = 1 + 2 * pt.POINT_BLOCK + 5
            with open(resumed, "w") as f:
                f.write("".join([lines[0], marked] + lines[2:cut]) + lines[cut][:7])
            self.run_tracer("grid", *arguments, "-o", resumed, "--resume")
            with open(resumed) as f:
                self.assertEqual(f.readlines(), [lines[0], marked] + lines[2:])


if __name__ == "__main__":
    unittest.main()
