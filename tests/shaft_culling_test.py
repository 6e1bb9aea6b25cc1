"""Shaft culling through the command line: stats.json's effects and the bake's per-link line, M1 without a
ray, the Cornell box culled against the brute force (--shaft-culling off), and the same bits for any
--threads."""
import json
import os
import re
import sys
import tempfile
import unittest

import numpy as np

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
sys.path.insert(0, os.path.join(SOURCE, "tests", "outputs"))
import bake_geometry  # noqa: E402
from bake_geometry import example  # noqa: E402
# Coarser than the default Feps so that both Cornell bakes take seconds; culling does not depend on it.
CORNELL_EPS = "0.1"
# Culled and brute-force bakes trace the same rays wherever a shaft may hold a patch, and every ray in an
# empty shaft arrives, so they measure the same bits; this leaves room for a single-precision ray that
# grazes a wall it only touches (one sample of one link).
RELATIVE_TOLERANCE = 1e-4


def bake(scene, outdir, *args):
    """stats.json and the printed lines of a bake that must succeed."""
    stderr = bake_geometry.bake(scene, outdir, *args, timeout=900)
    with open(os.path.join(outdir, "stats.json")) as f:
        return json.load(f), stderr


def vertices(ply_path):
    """Positions and linear radiosity of mesh.ply's vertices."""
    with open(ply_path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    count = int(re.search(rb"element vertex (\d+)", data[:end]).group(1))
    dtype = np.dtype([("position", "<f4", 3), ("radiosity", "<f4", 3), ("colour", "u1", 3)])
    v = np.frombuffer(data, dtype=dtype, count=count, offset=end)
    return v["position"], v["radiosity"].astype(np.float64)


def grouped(n):
    return f"{n:,}"


def polygon_area(corners):
    return 0.5 * np.linalg.norm(sum(np.cross(corners[i], corners[(i + 1) % len(corners)]) for i in range(len(corners))))


def covered_note(stats):
    """The effects line's last part, from stats.json: what only the inside of solids can see."""
    e = stats["effects"]
    if e["covered_patches"] == 0:
        return ""
    parts = "part of 1 patch" if e["covered_patches"] == 1 else f"parts of {grouped(e['covered_patches'])} patches"
    total = sum(o["area"] for o in stats["objects"])
    return f"; covered: {100 * e['covered_area'] / total:.1f}% of the surface ({parts}) faces only the inside of solids"


def effects_line(stderr):
    # The plan's own note starts alike ("visibility: traced (...)"); the per-link line counts links.
    lines = [line for line in stderr.splitlines() if line.startswith("visibility: ") and " link" in line]
    if len(lines) != 1:
        raise AssertionError(f"expected one effects line, got {lines}: {stderr}")
    return lines[0]


class ShaftCulling(unittest.TestCase):
    def check_counts(self, stats):
        effects = stats["effects"]
        self.assertEqual(effects["links_traced"] + effects["links_unoccluded"], stats["links"])
        self.assertLessEqual(effects["weight_occluders"], stats["patches"])
        self.assertLessEqual(effects["weight_elements_traced"], stats["elements"])

    def test_m1_casts_no_rays(self):
        with tempfile.TemporaryDirectory() as d:
            stats, stderr = bake(example("m1"), os.path.join(d, "m1"))
        effects = stats["effects"]
        self.assertFalse(effects["visibility"])
        self.assertGreater(stats["links"], 0)
        self.assertEqual(stats["rays"], 0)
        self.assertEqual(stats["gather"]["rays"], 0)
        self.assertEqual(stats["visibility"]["rays"], 0)
        self.check_counts(stats)
        self.assertEqual(effects["links_unoccluded"], stats["links"])
        self.assertEqual(effects["weight_elements_traced"], 0)
        self.assertEqual(effects["weight_emitters_traced"], 0)
        self.assertEqual(effects_line(stderr), f"visibility: none of {grouped(stats['links'])} links needs rays (nothing can occlude)")

    def test_culled_cornell_agrees_with_brute_force_with_fewer_rays(self):
        with tempfile.TemporaryDirectory() as d:
            on, on_err = bake(example("cornell"), os.path.join(d, "on"), "--eps", CORNELL_EPS, "--shaft-culling", "on")
            off, off_err = bake(example("cornell"), os.path.join(d, "off"), "--eps", CORNELL_EPS, "--shaft-culling", "off")
            on_positions, on_radiosity = vertices(os.path.join(d, "on", "mesh.ply"))
            off_positions, off_radiosity = vertices(os.path.join(d, "off", "mesh.ply"))
        # Fewer rays, in refinement and in the final gather.
        self.assertLess(on["rays"], off["rays"])
        self.assertLess(on["gather"]["rays"], off["gather"]["rays"])
        # The same results within the tolerance: links, each object's mean radiosity, every vertex.
        self.assertLessEqual(abs(on["links"] - off["links"]), 1e-3 * off["links"])
        for a, b in zip(on["objects"], off["objects"]):
            self.assertEqual(a["name"], b["name"])
            for x, y in zip(a["mean_radiosity"], b["mean_radiosity"]):
                self.assertLessEqual(abs(x - y), RELATIVE_TOLERANCE * abs(y), a["name"])
        self.assertEqual(on_positions.shape, off_positions.shape)
        self.assertTrue(np.array_equal(on_positions, off_positions))
        largest = float(off_radiosity.max())
        self.assertLessEqual(float(np.abs(on_radiosity - off_radiosity).max()), RELATIVE_TOLERANCE * largest)
        # The effects: every link counted once; only culling finds empty shafts, and occluders in the light's.
        for stats in (on, off):
            self.check_counts(stats)
            self.assertTrue(stats["effects"]["visibility"])
            self.assertEqual(stats["effects"]["weight_emitters_traced"], 1)  # one light
            self.assertGreater(stats["effects"]["weight_elements_traced"], 0)
        self.assertGreater(on["effects"]["links_unoccluded"], 0)
        self.assertGreater(on["effects"]["weight_occluders"], 0)
        self.assertEqual(off["effects"]["links_unoccluded"], 0)
        self.assertEqual(off["effects"]["weight_occluders"], 0)
        # The printed line says the same as stats.json.
        e = on["effects"]
        covered = covered_note(on)
        self.assertEqual(effects_line(on_err),
                         f"visibility: {grouped(e['links_traced'])} of {grouped(on['links'])} links need rays (the rest have "
                         f"empty shafts); weighting: 1 emitter, {grouped(e['weight_occluders'])} occluder"
                         f"{'' if e['weight_occluders'] == 1 else 's'} (rays from {grouped(e['weight_elements_traced'])} elements)"
                         + covered)
        e = off["effects"]
        self.assertEqual(effects_line(off_err),
                         f"visibility: all {grouped(off['links'])} links need rays (--shaft-culling off); weighting: 1 emitter "
                         f"(rays from {grouped(e['weight_elements_traced'])} elements)" + covered_note(off))

    def test_cornell_reports_what_its_blocks_and_lamp_cover(self):
        """The floor under the two blocks and the ceiling behind the lamp, against their areas from the OBJ's
        corners; within the leaves' resolution (3 x 3 points a leaf) at Feps 0.02 (at 0.1, with only the
        lamp's links weighted, the floor's leaves along the blocks are too coarse: 7% short)."""
        scene = bake_geometry.ObjScene(example("cornell"))
        covering = [f for f in scene.faces if f.object in ("short_block", "tall_block", "light") and abs(f.normal[1]) > 0.99]
        self.assertEqual(len(covering), 3)
        expected = sum(polygon_area(f.corners) for f in covering)
        with tempfile.TemporaryDirectory() as d:
            stats, _ = bake(example("cornell"), os.path.join(d, "cb"), "--eps", "0.02")
        self.assertEqual(stats["effects"]["covered_patches"], 2)  # the floor and the ceiling
        self.assertAlmostEqual(stats["effects"]["covered_area"] / expected, 1, delta=0.04)

    def test_culled_bakes_are_the_same_bits_for_any_thread_count(self):
        with tempfile.TemporaryDirectory() as d:
            baked = []
            for threads in ("1", "2"):
                out = os.path.join(d, "t" + threads)
                stats, _ = bake(example("cornell"), out, "--eps", CORNELL_EPS, "--threads", threads)
                with open(os.path.join(out, "mesh.ply"), "rb") as f:
                    baked.append((stats, f.read()))
        (one, one_mesh), (two, two_mesh) = baked
        self.assertEqual(one_mesh, two_mesh)
        self.assertEqual(one["rays"], two["rays"])
        for key in ("links_traced", "links_unoccluded", "weight_elements_traced", "weight_emitters_traced", "weight_occluders"):
            self.assertEqual(one["effects"][key], two["effects"][key], key)


if __name__ == "__main__":
    unittest.main()
