"""`cmake --install BUILD --prefix P` puts penumbra in P/bin, the study's scripts in
P/share/penumbra/study, the batch's Blender script in P/share/penumbra/batch and the Blender add-on
in P/share/penumbra/blender_addon; the installed penumbra finds its scripts there, relative to
itself, never in the sources."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

CMAKE = os.environ["PENUMBRA_CMAKE"]
BUILD = os.environ["PENUMBRA_BUILD_DIR"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
M3 = os.path.join(SOURCE, "examples", "m3", "m3.obj")
sys.path.insert(0, os.path.join(SOURCE, "tests", "batch"))
from blend_scene import blend_from_example  # noqa: E402


def files_under(folder):
    return {os.path.relpath(os.path.join(d, f), folder) for d, dirs, names in os.walk(folder)
            if "__pycache__" not in d for f in names}


def study(prefix, out):
    return subprocess.run([os.path.join(prefix, "bin", "penumbra"), "study", M3, "-o", out, "--oracles", "ceb", "--eps", "0.05",
                           "--grid", "8", "--progress", "plain"], capture_output=True, text=True, timeout=600)


class Installed(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.prefix = os.path.join(cls.tmp.name, "prefix")
        cls.install = subprocess.run([CMAKE, "--install", BUILD, "--prefix", cls.prefix], capture_output=True, text=True, timeout=300)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_layout(self):
        self.assertEqual(self.install.returncode, 0, self.install.stderr)
        self.assertTrue(os.access(os.path.join(self.prefix, "bin", "penumbra"), os.X_OK))
        scripts = {f for f in os.listdir(os.path.join(SOURCE, "study")) if f.endswith(".py")}
        self.assertEqual(set(os.listdir(os.path.join(self.prefix, "share", "penumbra", "study"))), scripts)
        addon = os.path.join(SOURCE, "blender_addon")
        if os.path.isdir(addon):  # installed when it existed at configure time: reconfigure if this fails
            self.assertEqual(files_under(os.path.join(self.prefix, "share", "penumbra", "blender_addon")), files_under(addon))
        self.assertEqual(os.listdir(os.path.join(self.prefix, "share", "penumbra", "batch")), ["blender_bake.py"])

    def test_installed_batch_bakes_a_blend_with_the_installed_addon(self):
        blend_from_example(os.path.join(SOURCE, "examples"), "m3", os.path.join(self.tmp.name, "blend"))
        manifest = os.path.join(self.tmp.name, "blend.json")
        with open(manifest, "w") as f:
            json.dump({"output": "blend_out", "defaults": {"eps": 0.1}, "scenes": [{"name": "m3", "scene": "blend/m3.blend"}]}, f)
        r = subprocess.run([os.path.join(self.prefix, "bin", "penumbra"), "batch", manifest, "--progress", "plain"],
                           capture_output=True, text=True, timeout=600)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.isfile(os.path.join(self.tmp.name, "blend", "m3.baked.blend")))
        broken = os.path.join(self.tmp.name, "broken_batch")
        shutil.copytree(self.prefix, broken, symlinks=True)
        script = os.path.join(broken, "share", "penumbra", "batch", "blender_bake.py")
        os.remove(script)
        r = subprocess.run([os.path.join(broken, "bin", "penumbra"), "batch", manifest, "--force", "--progress", "plain"],
                           capture_output=True, text=True, timeout=600)
        self.assertEqual(r.returncode, 6, "the scene fails: the installed penumbra looks for its script nowhere else")
        with open(os.path.join(self.tmp.name, "blend_out", "summary.json")) as f:
            self.assertIn(script, json.load(f)["scenes"][0]["message"])

    def test_installed_study_finds_its_scripts(self):
        out = os.path.join(self.tmp.name, "study")
        r = study(self.prefix, out)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ["study.csv", "report.md", "error_vs_time.png"]:  # the plots come from plot_study.py
            self.assertTrue(os.path.exists(os.path.join(out, name)), name)

    def test_without_its_scripts_the_installed_study_names_where_it_looked(self):
        broken = os.path.join(self.tmp.name, "broken")
        shutil.copytree(self.prefix, broken, symlinks=True)
        scripts = os.path.join(broken, "share", "penumbra", "study")
        os.remove(os.path.join(scripts, "plot_study.py"))
        out = os.path.join(self.tmp.name, "not-written")
        r = study(broken, out)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn(scripts, r.stderr)
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    sys.exit(unittest.main())
