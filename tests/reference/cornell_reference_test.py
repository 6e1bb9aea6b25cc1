"""The committed Cornell box reference (tests/data/reference/) is reproduced and agrees with exact values.

A fresh, smaller run of the path tracer with another seed must agree with every committed face mean
and with a sample of the committed floor cells within 4 combined standard errors; the committed floor
must agree with the exact direct light and with a third, independent path tracer. M4's committed
floor grid is held to a fresh run the same way.
"""

import csv
import json
import math
import os
import pathlib
import sys
import unittest

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
SOURCE = pathlib.Path(os.environ.get("PENUMBRA_SOURCE_DIR", HERE.parents[1]))
DATA = SOURCE / "tests" / "data" / "reference"
sys.path.insert(0, str(HERE))
import path_tracer as pt  # noqa: E402

SIGMAS = 4
# Monte Carlo, 4e7 samples: the unit light's flux fraction reaching the floor past the blocks.
F_LIGHT_TO_FLOOR, F_LIGHT_TO_FLOOR_SE = 0.123153, 0.00002
# Floor mean from another path tracer, for the light's radiance (18.387, 13.9873, 6.75357) used as its
# Ke, which is the examples' Ke over pi; quoted to +-0.2%.
THIRD_TRACER_FLOOR, THIRD_TRACER_RELATIVE_ERROR = np.array([0.1722, 0.0813, 0.0326]), 0.002


def committed_faces():
    with open(DATA / "cornell_faces.json") as f:
        return json.load(f)


def committed_grid(name="cornell_floor_grid"):
    with open(DATA / f"{name}.csv") as f:
        rows = list(csv.DictReader(f))
    with open(DATA / f"{name}.json") as f:
        return rows, json.load(f)


class CornellReference(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scene = pt.load_obj(str(SOURCE / "examples" / "cornell" / "cornell.obj"))
        cls.committed = committed_faces()

    def assert_within_combined_error(self, fresh, fresh_se, committed, committed_se, what):
        fresh, fresh_se, committed, committed_se = (np.asarray(a, float)
                                                    for a in (fresh, fresh_se, committed, committed_se))
        bound = SIGMAS * np.hypot(fresh_se, committed_se)
        self.assertTrue(np.all(np.abs(fresh - committed) <= bound),
                        f"{what}: fresh {fresh} +- {fresh_se} vs committed {committed} +- {committed_se}")

    def test_committed_faces_are_this_scenes(self):
        faces = self.committed["faces"]
        self.assertEqual(len(faces), len(self.scene.face_area))
        for f, face in enumerate(faces):
            self.assertEqual(face["object"], self.scene.object_names[self.scene.face_object[f]])
            self.assertEqual(face["obj_line"], self.scene.face_line[f])
            self.assertAlmostEqual(face["area"], self.scene.face_area[f], delta=1e-6 * face["area"])

    def test_committed_face_means_reach_their_stated_error(self):
        for face in self.committed["faces"]:
            lit = np.array(face["B"]) > 0
            relative = np.array(face["B_se"])[lit] / np.array(face["B"])[lit]
            self.assertTrue(np.all(relative <= 1.1 * self.committed["target_error"]), face)

    def test_a_fresh_run_reproduces_every_face_and_object(self):
        fresh = pt.face_means(pt.PathTracer(self.scene), 24000, seed=1001)
        for f, face in enumerate(self.committed["faces"]):
            for key in ("B", "direct"):
                self.assert_within_combined_error(fresh[key][f], fresh[key + "_se"][f], face[key], face[key + "_se"],
                                                  f"face {f} ({face['object']}) {key}")
        for name, fresh_object in pt.object_means(self.scene, fresh).items():
            committed = self.committed["objects"][name]
            self.assert_within_combined_error(fresh_object["B"], fresh_object["B_se"], committed["B"],
                                              committed["B_se"], name)

    def test_committed_floor_has_the_exact_direct_light(self):
        floor = self.committed["objects"]["floor"]
        kd = self.scene.material_kd[self.scene.material_names.index("white")]
        ke = self.scene.material_ke[self.scene.material_names.index("light")]
        exact = kd * ke * (130.0 * 105.0) / ((552.8 + 549.6) / 2 * 559.2) * F_LIGHT_TO_FLOOR
        bound = SIGMAS * np.hypot(floor["direct_se"], exact * F_LIGHT_TO_FLOOR_SE / F_LIGHT_TO_FLOOR)
        self.assertTrue(np.all(np.abs(np.array(floor["direct"]) - exact) <= bound), (floor["direct"], exact))

    def test_committed_floor_agrees_with_a_third_path_tracer(self):
        floor = self.committed["objects"]["floor"]
        mean, se = np.array(floor["B"]) / math.pi, np.array(floor["B_se"]) / math.pi
        self.assert_within_combined_error(mean, se, THIRD_TRACER_FLOOR,
                                          THIRD_TRACER_RELATIVE_ERROR * THIRD_TRACER_FLOOR, "floor over pi")

    def test_a_fresh_run_reproduces_a_sample_of_floor_cells(self):
        self.check_grid_sample(self.scene, "cornell_floor_grid", stride=61, paths=4000)

    def test_a_fresh_run_reproduces_a_sample_of_m4_floor_cells(self):
        m4 = pt.load_obj(str(SOURCE / "examples" / "m4" / "m4.obj"))
        self.check_grid_sample(m4, "m4_floor_grid32", stride=67, paths=2000)

    def check_grid_sample(self, scene, name, stride, paths):
        """The committed grid is the study's grid of this scene, and every stride-th cell agrees with a
        fresh run of `paths` paths (another seed) within the combined error."""
        rows, definition = committed_grid(name)
        grid = pt.receiver_grid(scene, definition["receiver"], definition["n"])
        for key in ("origin", "u_axis", "v_axis", "normal"):
            self.assertTrue(np.allclose(grid[key], definition[key], rtol=0, atol=1e-9 * scene.diagonal), key)
        self.assertEqual([(int(r["i"]), int(r["j"])) for r in rows], list(zip(grid["i"], grid["j"])))
        cells = np.arange(0, len(rows), stride)
        fresh = pt.point_radiosity(pt.PathTracer(scene), grid["points"][cells],
                                   np.tile(grid["normal"], (len(cells), 1)), paths, seed=1002)
        for k, cell in enumerate(cells):
            row = rows[cell]
            self.assert_within_combined_error(fresh["B"][k], fresh["B_se"][k], [float(row[c]) for c in "rgb"],
                                              [float(row[c + "_se"]) for c in "rgb"], f"cell {row['i']},{row['j']}")

    def test_the_floor_cells_average_to_the_floor_mean(self):
        # The cells tile the floor's bounding rectangle (the floor but for a 3.2 mm sliver), so the
        # mean of their centres is the floor mean up to the midpoint rule's error where the blocks'
        # outlines cross cells, well within the floor mean's 0.3%.
        rows, _ = committed_grid()
        cells = np.array([[float(r[c]) for c in "rgb"] for r in rows])
        cells_se = np.array([[float(r[c + "_se"]) for c in "rgb"] for r in rows])
        floor = self.committed["objects"]["floor"]
        self.assert_within_combined_error(cells.mean(0), np.sqrt((cells_se ** 2).sum(0)) / len(cells), floor["B"],
                                          floor["B_se"], "mean of the floor's cells")


if __name__ == "__main__":
    unittest.main()
