"""penumbra bench-rays: it traces the ray count asked for, and VisibilityOracle::visible, plain
rtcOccluded16 and plain rtcOccluded1 give the same occlusion answer on every segment (counted, never
timed); between two facing squares with nothing between them no segment is blocked."""
import json
import os
import subprocess
import sys
import unittest

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
PATHS = {"visible", "occluded16", "occluded1"}


def example(name):
    return os.path.join(SOURCE, "examples", name, name + ".obj")


def obj_triangles(path):
    """Triangles of an OBJ's faces, counted from the file: a face of n corners is n - 2."""
    with open(path) as f:
        return sum(len(line.split()) - 3 for line in f if line.startswith("f "))


def run(*args):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=600)


class BenchRays(unittest.TestCase):
    def bench(self, scene, *args):
        r = run("bench-rays", example(scene), "--json", *args)
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        self.assertEqual(len(lines), 1, r.stdout)
        return json.loads(lines[0])

    def test_three_paths_agree_on_every_segment_of_the_cornell_box(self):
        rays = 20011  # not a multiple of 16: the last packet is partly empty
        for mode, depth in (("coherent", "0"), ("coherent", "5"), ("random", "0")):
            blocked = set()
            for threads in ("1", "2"):
                result = self.bench("cornell", "--rays", str(rays), "--threads", threads, "--" + mode, "--depth", depth)
                self.assertEqual(result["segments"], rays)
                self.assertEqual(result["mode"], mode)
                self.assertEqual(result["depth"], int(depth))
                self.assertEqual(result["threads"], int(threads))
                self.assertEqual(result["triangles"], obj_triangles(example("cornell")))
                paths = result["paths"]
                self.assertEqual(set(paths), PATHS)
                for name, path in paths.items():
                    self.assertEqual(path["rays"], rays, (mode, depth, name))
                    for seconds, rate in (("thread_seconds", "rays_per_thread_second"), ("thread_cpu_seconds", "rays_per_cpu_second")):
                        self.assertGreater(path[seconds], 0, (mode, name, seconds))
                        self.assertAlmostEqual(path[rate] * path[seconds], rays, delta=1e-6 * rays)
                    blocked.add(path["blocked"])
                for name in ("occluded16", "occluded1"):
                    self.assertEqual(paths[name]["disagreements"], 0, (mode, depth, name))
            # The same segments on any thread count, answered alike by every path; the blocks and the
            # light's edges hide some of them.
            self.assertEqual(len(blocked), 1, (mode, depth, blocked))
            self.assertTrue(0 < blocked.pop() < rays, (mode, depth))

    def test_nothing_is_blocked_between_two_facing_squares(self):
        for mode in ("--coherent", "--random"):
            result = self.bench("m1", "--rays", "5000", mode)
            for name, path in result["paths"].items():
                self.assertEqual(path["rays"], 5000, name)
                self.assertEqual(path["blocked"], 0, (mode, name))

    def test_table_names_every_path(self):
        r = run("bench-rays", example("m1"), "--rays", "1000")
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in PATHS:
            self.assertIn(name, r.stdout)
        self.assertIn("Mrays/thread-s", r.stdout)

    def test_bad_arguments_are_usage_errors(self):
        for bad in (["--rays", "0"], ["--rays", "many"], ["--coherent", "--random"], ["--threads", "-1"], ["--depth", "17"]):
            r = run("bench-rays", example("m1"), *bad)
            self.assertEqual(r.returncode, 2, (bad, r.stderr))
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertEqual(r.stdout, "", bad)


if __name__ == "__main__":
    sys.exit(unittest.main())
