"""scripts/compare_stats.py: one build against itself is identical; a bake with other settings is not."""
import os
import subprocess
import sys
import unittest

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
SCRIPT = os.path.join(SOURCE, "scripts", "compare_stats.py")
SCENES = [os.path.join(SOURCE, "examples", name, name + ".obj") for name in ("m1", "m3")]


def compare(*arguments):
    return subprocess.run(["/usr/bin/python3", SCRIPT, CLI, CLI, *SCENES, *arguments], capture_output=True, text=True, timeout=600)


class CompareStats(unittest.TestCase):
    def test_a_build_against_itself_is_identical(self):
        r = compare("--", "--eps", "0.05")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(r.stdout.count("identical"), len(SCENES), r.stdout)

    def test_other_settings_are_a_difference(self):
        r = compare("--", "--eps", "0.05", "--", "--samples", "4")  # fewer kernel samples: other links
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertEqual(r.stdout.count("DIFFERENT"), len(SCENES), r.stdout)
        self.assertIn("links:", r.stdout)

    def test_a_failed_bake_is_not_a_comparison(self):
        r = compare("--", "--eps", "-1")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--eps", r.stderr)


if __name__ == "__main__":
    sys.exit(unittest.main())
