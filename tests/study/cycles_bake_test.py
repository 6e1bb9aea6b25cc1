"""study/cycles_bake.py run in the real Blender: its bake against exact point-to-polygon form factors.

The floor fixture is lit only directly (the emitter reflects nothing, the world is black), so the
floor's radiosity over Kd is the form factor from the cell's centre to the emitter, known exactly
from Lambert's contour formula. Fails, does not skip, when Blender is missing.
"""

import csv
import json
import os
import pathlib
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

SOURCE_DIR = pathlib.Path(os.environ.get("PENUMBRA_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))
BAKE_SCRIPT = SOURCE_DIR / "study" / "cycles_bake.py"
FIXTURES = SOURCE_DIR / "tests" / "data" / "cycles"
FLOOR_REFLECTANCE = 0.8  # Kd of "white" in materials.mtl
EMITTER = np.array([[-0.25, 1, -1.25], [0.75, 1, -1.25], [0.75, 1, -0.25], [-0.25, 1, -0.25]])
FLOOR_GRID = {"receiver": "floor", "n": 8, "origin": [-2, 0, -2], "u_axis": [4, 0, 0],
              "v_axis": [0, 0, 4], "normal": [0, 1, 0]}
CEILING_GRID = {"receiver": "ceiling", "n": 4, "origin": [-1, 1.5, -1], "u_axis": [2, 0, 0],
                "v_axis": [0, 0, 2], "normal": [0, -1, 0]}


def point_to_polygon_form_factor(points, normal, polygon):
    """Lambert's contour formula for points with a common normal, the polygon above their plane."""
    total = np.zeros(len(points))
    for start, end in zip(polygon, np.roll(polygon, -1, axis=0)):
        to_start, to_end = start - points, end - points
        cross = np.cross(to_start, to_end)
        cross_length = np.linalg.norm(cross, axis=1)
        angle = np.arctan2(cross_length, np.einsum("ij,ij->i", to_start, to_end))
        total += angle * (cross @ normal) / cross_length
    return np.abs(total) / (2 * np.pi)


def cell_centres(grid):
    n = grid["n"]
    steps = (np.arange(n) + 0.5) / n
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    centres = (np.array(grid["origin"]) + steps[i][..., None] * np.array(grid["u_axis"])
               + steps[j][..., None] * np.array(grid["v_axis"]))
    return centres  # [i, j, xyz]


def read_grid_csv(path, n):
    """Returns rgb[i, j] and checks the file has each cell exactly once."""
    rgb = np.full((n, n, 3), np.nan)
    with open(path) as grid_csv:
        rows = list(csv.DictReader(grid_csv))
    assert len(rows) == n * n, f"{path}: {len(rows)} rows for {n}x{n} cells"
    for row in rows:
        rgb[int(row["i"]), int(row["j"])] = [float(row[c]) for c in "rgb"]
    assert not np.isnan(rgb).any(), f"{path}: some cells are missing"
    return rgb


def run_bake(scene, grid, samples, out_dir):
    blender = shutil.which("blender")
    if blender is None:
        raise AssertionError("blender is not on PATH: the Cycles peer cannot be tested")
    grid_path = pathlib.Path(out_dir) / "grid.json"
    grid_path.write_text(json.dumps(grid))
    command = [blender, "-b", "--factory-startup", "-noaudio", "--python", str(BAKE_SCRIPT), "--",
               "--scene", str(scene), "--grid", str(grid_path), "--out-dir", str(out_dir),
               "--threads", "2"]
    for count in samples:
        command += ["--samples", str(count)]
    return subprocess.run(command, capture_output=True, text=True, timeout=600)


class LambertFormulaTest(unittest.TestCase):
    def test_matches_reference_values_for_a_coaxial_unit_square(self):
        for height, expected in ((0.5, 0.5541264240), (1.0, 0.2394564705), (2.0, 0.0734776348)):
            square = np.array([[-0.5, height, -0.5], [0.5, height, -0.5], [0.5, height, 0.5],
                               [-0.5, height, 0.5]])
            value = point_to_polygon_form_factor(np.zeros((1, 3)), np.array([0.0, 1.0, 0.0]),
                                                 square)[0]
            self.assertAlmostEqual(value, expected, delta=1e-9)


class FloorBakeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out_dir = tempfile.mkdtemp(prefix="cycles_bake_test_")
        cls.result = run_bake(FIXTURES / "square_over_floor.obj", FLOOR_GRID, [64, 512],
                              cls.out_dir)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out_dir)

    def setUp(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)

    def test_baked_radiosity_over_kd_is_the_form_factor_at_each_cell_centre(self):
        n = FLOOR_GRID["n"]
        rgb = read_grid_csv(pathlib.Path(self.out_dir) / "cycles_512.csv", n)
        np.testing.assert_allclose(rgb[..., 1], rgb[..., 0], rtol=1e-6)
        np.testing.assert_allclose(rgb[..., 2], rgb[..., 0], rtol=1e-6)
        exact = point_to_polygon_form_factor(cell_centres(FLOOR_GRID).reshape(-1, 3),
                                             np.array([0.0, 1.0, 0.0]), EMITTER).reshape(n, n)
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        # Cycles 3.4 mirrors jittered bake samples back into their triangle, which biases texels
        # cut by a triangle edge: the fixture's floor is split along x = z, the cells i == j.
        checked = (exact > 0.01) & (i != j)
        self.assertGreater(checked.sum(), 40)
        relative_error = rgb[..., 0] / FLOOR_REFLECTANCE / exact - 1
        self.assertLess(np.abs(relative_error[checked]).max(), 0.05,
                        f"relative error per cell (i across, j down):\n{relative_error.T}")

    def test_cell_under_the_emitter_centre_sees_the_coaxial_form_factor(self):
        rgb = read_grid_csv(pathlib.Path(self.out_dir) / "cycles_512.csv", FLOOR_GRID["n"])
        # Cell (4, 2) is centred at (0.25, 0, -0.75), right below the emitter's centre.
        self.assertAlmostEqual(rgb[4, 2, 0] / FLOOR_REFLECTANCE, 0.2394564705,
                               delta=0.03 * 0.2394564705)

    def test_every_sample_count_writes_its_grid_and_timings(self):
        for samples in (64, 512):
            read_grid_csv(pathlib.Path(self.out_dir) / f"cycles_{samples}.csv", FLOOR_GRID["n"])
            info = json.loads((pathlib.Path(self.out_dir) / f"cycles_{samples}.json").read_text())
            self.assertEqual(info["samples"], samples)
            self.assertGreater(info["bake_seconds"], 0)
            self.assertGreaterEqual(info["process_seconds"], info["bake_seconds"])
            self.assertTrue(info["blender"])


class OneSidedEmitterTest(unittest.TestCase):
    def test_emitter_back_face_leaves_the_ceiling_behind_it_black(self):
        with tempfile.TemporaryDirectory(prefix="cycles_bake_test_") as out_dir:
            result = run_bake(FIXTURES / "ceiling_behind_emitter.obj", CEILING_GRID, [16], out_dir)
            self.assertEqual(result.returncode, 0, result.stderr)
            rgb = read_grid_csv(pathlib.Path(out_dir) / "cycles_16.csv", CEILING_GRID["n"])
        # A two-sided emitter would give Kd times a form factor of up to 0.554 here.
        self.assertLess(np.abs(rgb).max(), 1e-6)


class FailureTest(unittest.TestCase):
    def test_missing_receiver_exits_non_zero_with_one_clear_line(self):
        with tempfile.TemporaryDirectory(prefix="cycles_bake_test_") as out_dir:
            grid = dict(FLOOR_GRID, receiver="table")
            result = run_bake(FIXTURES / "square_over_floor.obj", grid, [1], out_dir)
        self.assertNotEqual(result.returncode, 0)
        self.assertIn("cycles_bake: ", result.stderr)
        self.assertIn("no object 'table' (objects: floor, light)", result.stderr)


if __name__ == "__main__":
    unittest.main()
