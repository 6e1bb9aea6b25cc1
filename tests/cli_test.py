"""The penumbra command line: help, version, errors with exit codes, stats.json, probes."""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]


def example(name):
    return os.path.join(SOURCE, "examples", name, name + ".obj")


def run(*args):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=600)


def point_to_square(h):
    """Form factor from a point to a coaxial parallel unit square at height h (Lambert contour)."""
    corners = [(-0.5, h, -0.5), (0.5, h, -0.5), (0.5, h, 0.5), (-0.5, h, 0.5)]
    total = 0.0
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        cross = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
        norm = math.sqrt(sum(c * c for c in cross))
        theta = math.atan2(norm, sum(x * y for x, y in zip(a, b)))
        total += theta * cross[1] / norm
    return abs(total) / (2 * math.pi)


class CommandLine(unittest.TestCase):
    def test_help_lists_the_commands_and_options(self):
        r = run("--help")
        self.assertEqual(r.returncode, 0)
        self.assertIn("bake", r.stdout)
        r = run("bake", "--help")
        self.assertEqual(r.returncode, 0)
        for option in ["--oracle", "--eps", "--T", "--samples", "--min-area", "--lower-bound", "--tol", "--threads", "--probe", "--progress"]:
            self.assertIn(option, r.stdout)

    def test_version(self):
        r = run("--version")
        self.assertEqual(r.returncode, 0)
        self.assertRegex(r.stdout, r"penumbra \d+\.\d+\.\d+")

    def test_unknown_option_is_a_usage_error(self):
        r = run("bake", example("m1"), "-o", "x", "--no-such-option")
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1)

    def test_bad_option_value(self):
        with tempfile.TemporaryDirectory() as d:
            for bad in (["--eps", "-1"], ["--oracle", "xyz"], ["--samples", "0"], ["--samples", "many"], ["--lower-bound", "maybe"],
                        ["--max-links", "-1"], ["--gather-eps", "0.01x"]):
                r = run("bake", example("m1"), "-o", os.path.join(d, "o"), *bad)
                self.assertEqual(r.returncode, 2, bad)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertFalse(os.path.exists(os.path.join(d, "o")))

    def test_bad_choice_names_the_choices(self):
        with tempfile.TemporaryDirectory() as d:
            for option, choices in (("--transport", ["independent", "mean", "midpoint"]), ("--reconstruction", ["gather", "smooth"]),
                                    ("--lower-bound", ["sampled", "zero"])):
                r = run("bake", example("m1"), "-o", os.path.join(d, "o"), option, "sideways")
                self.assertEqual(r.returncode, 2, option)
                self.assertIn(option, r.stderr)
                for choice in choices:
                    self.assertIn(choice, r.stderr)
                self.assertFalse(os.path.exists(os.path.join(d, "o")))

    def test_missing_file_names_it(self):
        with tempfile.TemporaryDirectory() as d:
            r = run("bake", os.path.join(d, "nowhere.obj"), "-o", os.path.join(d, "o"))
            self.assertEqual(r.returncode, 3)
            self.assertIn("nowhere.obj", r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1)

    def test_stats_and_probe(self):
        with tempfile.TemporaryDirectory() as d:
            probes = os.path.join(d, "points.csv")
            with open(probes, "w") as f:
                f.write("x,y,z,nx,ny,nz\n0.5,0,0.5,0,1,0\n0.25,0,0.75,0,1,0\n0.5,1,0.5,0,-1,0\n")
            out = os.path.join(d, "out")
            r = run("bake", example("m1"), "-o", out, "--oracle", "ceb", "--eps", "0.001", "--probe", probes, "--progress", "json")
            self.assertEqual(r.returncode, 0, r.stderr)
            events = [json.loads(line) for line in r.stderr.splitlines()]
            self.assertIn("progress", {e["event"] for e in events})
            self.assertEqual(events[-1]["event"], "done")
            with open(os.path.join(out, "stats.json")) as f:
                stats = json.load(f)
            for key in ["oracle", "eps", "T", "samples", "patches", "elements", "leaves", "links", "rays", "iterations", "residual", "seconds", "objects"]:
                self.assertIn(key, stats)
            for key in ["load", "refine", "solve", "write", "total"]:
                self.assertGreaterEqual(stats["seconds"][key], 0)
            self.assertGreaterEqual(stats["seconds"]["total"], stats["seconds"]["write"] + stats["seconds"]["refine"])
            self.assertEqual(stats["patches"], 2)
            self.assertEqual(stats["rays"], 0)  # nothing can occlude between two facing squares
            names = {o["name"]: o for o in stats["objects"]}
            self.assertAlmostEqual(names["receiver"]["area"], 1.0, places=9)
            with open(os.path.join(out, "probe.csv")) as f:
                rows = list(csv.DictReader(f))
            self.assertEqual(list(rows[0].keys()), ["x", "y", "z", "r", "g", "b"])
            self.assertEqual(len(rows), 3)
            # Receiver centre: Kd 0.5 times the point-to-square form factor at height 1.
            self.assertAlmostEqual(float(rows[0]["r"]) / (0.5 * point_to_square(1.0)), 1.0, delta=0.02)
            self.assertAlmostEqual(point_to_square(1.0), 0.2394564705, places=9)
            self.assertAlmostEqual(float(rows[2]["r"]), 1.0, delta=1e-9)  # the emitter's own Ke
            self.assertTrue(os.path.exists(os.path.join(out, "mesh.ply")))
            self.assertEqual(stats["visibility"]["rays"], 0)

    def test_every_phase_reports_until_it_finishes(self):
        # The gather at the leaves, the vertices and the lightmaps' texels are long on large scenes:
        # each is a phase of its own whose last report is its whole total.
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "out")
            r = run("bake", example("cornell"), "-o", out, "--eps", "0.05", "--lightmaps", "--lightmap-res", "32",
                    "--progress", "json")
            self.assertEqual(r.returncode, 0, r.stderr)
            events = [json.loads(line) for line in r.stderr.splitlines()]
            phases = [e["phase"] for e in events if e["event"] == "phase"]
            for earlier, later in [("refine", "gather"), ("gather", "vertices"), ("vertices", "lightmaps")]:
                self.assertLess(phases.index(earlier), phases.index(later), phases)
            for phase in ["gather", "vertices", "lightmaps"]:
                reports = [e for e in events if e["event"] == "progress" and e["phase"] == phase]
                self.assertGreater(reports[-1]["total"], 0, phase)
                self.assertEqual(reports[-1]["done"], reports[-1]["total"], phase)
                self.assertTrue(all(a["done"] <= b["done"] for a, b in zip(reports, reports[1:])), phase)

    def test_stats_time_the_visibility_work(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "out")
            r = run("bake", example("m3"), "-o", out, "--threads", "2", "--progress", "none")
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(out, "stats.json")) as f:
                stats = json.load(f)
        visibility, refine = stats["visibility"], stats["visibility"]["refine"]
        # The oracle's own count against the refiner's and the gather's: every ray either made is timed.
        self.assertEqual(refine["rays"], stats["rays"])
        self.assertEqual(visibility["rays"], stats["rays"] + stats["gather"]["rays"])
        self.assertGreater(stats["gather"]["rays"], 0)
        self.assertGreater(refine["thread_seconds"], 0)
        self.assertGreater(visibility["thread_seconds"], refine["thread_seconds"])
        # Summed over threads, the time inside the oracle fits in the bake's time on its two threads.
        self.assertLess(visibility["thread_seconds"], 2 * stats["seconds"]["total"])
        for work in (visibility, refine):
            self.assertAlmostEqual(work["rays_per_thread_second"] * work["thread_seconds"], work["rays"], delta=1e-6 * work["rays"])


if __name__ == "__main__":
    sys.exit(unittest.main())
