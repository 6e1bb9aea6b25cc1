"""`penumbra batch` end to end on copies of examples m1, m2 and box_on_floor at coarse settings:
GNU parallel runs the shards and their merged outputs equal the unsharded run's byte for byte; a
rerun skips every scene and touches nothing; changing a Kd rebakes only the scene whose MTL it is;
a malformed OBJ fails alone with its file:line; manifest mistakes are named; Ctrl-C stops the bake
under way and leaves no result that looks finished; a .blend is baked by Blender into
NAME.baked.blend, the original untouched."""
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
from blend_scene import blend_from_example  # noqa: E402

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
EXAMPLES = os.path.join(SOURCE, "examples")
SCENES = ["m1", "m2", "box_on_floor"]


def batch(*args, timeout=300):
    return subprocess.run([CLI, "batch", *args, "--progress", "plain"], capture_output=True, text=True, timeout=timeout)


def write_manifest(folder, name, manifest):
    path = os.path.join(folder, name)
    with open(path, "w") as f:
        json.dump(manifest, f, indent=1)
    return path


def small_manifest(output):
    return {"output": output, "defaults": {"eps": 0.05, "vertex_colors": True},
            "scenes": [{"name": "m1", "scene": "scenes/m1/m1.obj"},
                       {"name": "m2", "scene": "scenes/m2/m2.obj", "settings": {"oracle": "ceb"}},
                       {"name": "box", "scene": "scenes/box_on_floor/box_on_floor.obj",
                        "settings": {"lightmaps": True, "lightmap_res": 16}},
                       {"name": "m1_smooth", "scene": "scenes/m1/m1.obj", "settings": {"reconstruction": "smooth"}}]}


def summary(output, stem="summary"):
    with open(os.path.join(output, stem + ".json")) as f:
        return json.load(f)


def statuses(output):
    return {scene["name"]: scene["status"] for scene in summary(output)["scenes"]}


def tree(folder):
    """Relative path: bytes of every file; of stats.json, all but the timings (the visibility oracle's
    too, not its rays), the thread count, the peak memory and the automatic memory budget (results are the
    same bits for any count, which this compares too; the budget follows the memory free when each bake
    starts)."""
    files = {}
    for directory, _, names in os.walk(folder):
        for name in names:
            path = os.path.join(directory, name)
            with open(path, "rb") as f:
                content = f.read()
            if name == "stats.json":
                stats = json.loads(content)
                del stats["seconds"], stats["settings"]["threads"], stats["peak_memory_mib"], stats["settings"]["memory-budget"]
                for work in (stats["visibility"], stats["visibility"]["refine"]):
                    del work["thread_seconds"], work["rays_per_thread_second"]
                content = json.dumps(stats, sort_keys=True).encode()
            files[os.path.relpath(path, folder)] = content
    return files


def read_text(path):
    """The file's text, or "" while it does not exist."""
    try:
        with open(path) as f:
            return f.read()
    except FileNotFoundError:
        return ""


def snapshot(folder):
    """Relative path: (mtime in ns, sha256) of every file."""
    result = {}
    for directory, _, names in os.walk(folder):
        for name in names:
            path = os.path.join(directory, name)
            with open(path, "rb") as f:
                result[os.path.relpath(path, folder)] = (os.stat(path).st_mtime_ns, hashlib.sha256(f.read()).hexdigest())
    return result


class Batch(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="penumbra_batch_test_")
        cls.folder = cls.tmp.name
        for scene in SCENES:
            shutil.copytree(os.path.join(EXAMPLES, scene), os.path.join(cls.folder, "scenes", scene))
        cls.whole = os.path.join(cls.folder, "whole")
        cls.manifest = write_manifest(cls.folder, "manifest.json", small_manifest("whole"))
        cls.first = batch(cls.manifest, "--jobs", "2")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_1_every_scene_is_baked_with_its_summary(self):
        self.assertEqual(self.first.returncode, 0, self.first.stderr)
        result = summary(self.whole)
        self.assertEqual([s["name"] for s in result["scenes"]], ["m1", "m2", "box", "m1_smooth"])
        self.assertEqual(result["counts"], {"baked": 4, "skipped": 0, "failed": 0})
        for scene in result["scenes"]:
            with open(os.path.join(self.whole, scene["name"], "stats.json")) as f:
                stats = json.load(f)
            self.assertEqual(scene["figures"]["links"], stats["links"])
            self.assertEqual(stats["settings"]["eps"], 0.05)
            for output in scene["outputs"]:
                self.assertTrue(os.path.isfile(os.path.join(self.whole, output)), output)
        box = next(s for s in result["scenes"] if s["name"] == "box")
        self.assertIn("box/lightmaps/floor.exr", box["outputs"])
        with open(os.path.join(self.whole, "m2", "stats.json")) as f:
            self.assertEqual(json.load(f)["oracle"], "ceb", "a scene's own setting over the defaults")
        with open(os.path.join(self.whole, "summary.md")) as f:
            self.assertIn("| [box](box/) | baked |", f.read())

    def test_2_gnu_parallel_shards_merge_into_the_whole_run(self):
        sharded = os.path.join(self.folder, "sharded")
        manifest = write_manifest(self.folder, "sharded.json", small_manifest("sharded"))
        run = subprocess.run(["parallel", "--halt", "never", CLI, "batch", manifest, "--shard", "{}/3", "--progress", "none",
                              ":::", "0", "1", "2"], capture_output=True, text=True, timeout=300)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertEqual([s["name"] for s in summary(sharded, "summary.shard-1-of-3")["scenes"]], ["m2"])
        merged = batch("--merge", sharded)
        self.assertEqual(merged.returncode, 0, merged.stderr)
        whole, parts = summary(self.whole), summary(sharded)
        self.assertEqual([(s["name"], s["status"], s["figures"]) for s in parts["scenes"]],
                         [(s["name"], s["status"], s["figures"]) for s in whole["scenes"]])
        for scene in ["m1", "m2", "box", "m1_smooth"]:
            self.assertEqual(tree(os.path.join(sharded, scene)), tree(os.path.join(self.whole, scene)), scene)
        os.remove(os.path.join(sharded, "summary.shard-2-of-3.json"))
        missing = batch("--merge", sharded)
        self.assertEqual(missing.returncode, 3)
        self.assertIn("shard 2 of 3 has no summary", missing.stderr)

    def test_3_a_rerun_skips_every_scene_and_touches_nothing(self):
        before = snapshot(self.whole)
        rerun = batch(self.manifest)
        self.assertEqual(rerun.returncode, 0, rerun.stderr)
        self.assertEqual(set(statuses(self.whole).values()), {"skipped"})
        after = snapshot(self.whole)
        for path in before:
            if not path.startswith("summary"):
                self.assertEqual(after[path], before[path], path)

    def test_4_changing_a_kd_rebakes_only_the_scene_of_that_mtl(self):
        mtl = os.path.join(self.folder, "scenes", "m2", "m2.mtl")
        with open(mtl) as f:
            text = f.read()
        self.assertIn("Kd 0.5 0.5 0.5", text)
        with open(mtl, "w") as f:
            f.write(text.replace("Kd 0.5 0.5 0.5", "Kd 0.4 0.5 0.5", 1))
        before = snapshot(os.path.join(self.whole, "m1"))
        run = batch(self.manifest)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertEqual(statuses(self.whole), {"m1": "skipped", "m2": "baked", "box": "skipped", "m1_smooth": "skipped"})
        self.assertEqual(snapshot(os.path.join(self.whole, "m1")), before)
        forced = batch(self.manifest, "--force")
        self.assertEqual(set(statuses(self.whole).values()), {"baked"}, forced.stderr)

    def test_broken_scene_fails_alone_with_its_line(self):
        broken = os.path.join(self.folder, "scenes", "m1", "broken.obj")
        with open(os.path.join(self.folder, "scenes", "m1", "m1.obj")) as f:
            lines = f.read().splitlines()
        line = next(k for k, text in enumerate(lines) if text.startswith("v ")) + 1
        lines[line - 1] = "v 0 0 oops"
        with open(broken, "w") as f:
            f.write("\n".join(lines) + "\n")
        own = subprocess.run([CLI, "bake", broken, "-o", os.path.join(self.folder, "alone")], capture_output=True, text=True)
        manifest = write_manifest(self.folder, "broken.json", {
            "output": "broken_out", "defaults": {"eps": 0.05},
            "scenes": [{"name": "broken", "scene": "scenes/m1/broken.obj"}, {"name": "m2", "scene": "scenes/m2/m2.obj"},
                       {"name": "missing", "scene": "scenes/none.obj"}]})
        run = batch(manifest)
        self.assertEqual(run.returncode, 6, run.stderr)
        result = summary(os.path.join(self.folder, "broken_out"))
        failed, baked, missing = result["scenes"]
        self.assertEqual((missing["status"], missing["exit_code"]), ("failed", 3))
        self.assertIn("none.obj: no such file", missing["message"])
        self.assertEqual((failed["status"], failed["exit_code"], baked["status"]), ("failed", 3, "baked"))
        self.assertIn(f"broken.obj:{line}: vertex coordinate 'oops'", failed["message"])
        self.assertTrue(own.stderr.strip().endswith(failed["message"]), "the message penumbra bake gives")
        self.assertFalse(os.path.exists(os.path.join(self.folder, "broken_out", "broken", "batch-stamp.json")))

    def test_manifest_mistakes_are_named(self):
        unknown = write_manifest(self.folder, "unknown.json", {
            "output": "x", "scenes": [{"name": "m1", "scene": "scenes/m1/m1.obj", "settings": {"epss": 0.1}}]})
        run = batch(unknown)
        self.assertEqual(run.returncode, 3)
        self.assertIn(f"{unknown}: scene 'm1': unknown setting 'epss'", run.stderr)
        syntax = os.path.join(self.folder, "syntax.json")
        with open(syntax, "w") as f:
            f.write('{"output": "x",\n "scenes": [\n  {"name": "m1" "scene": "scenes/m1/m1.obj"}]}\n')
        run = batch(syntax)
        self.assertEqual(run.returncode, 3)
        self.assertIn(f"{syntax}:3: not JSON", run.stderr)
        for shard in ["3/3", "-1/2", "1/0", "one"]:
            run = batch(self.manifest, "--shard", shard)
            self.assertEqual(run.returncode, 2, shard)
            self.assertIn("--shard", run.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.folder, "x")))

    def test_ctrl_c_stops_the_bake_under_way(self):
        output = os.path.join(self.folder, "interrupted")
        manifest = write_manifest(self.folder, "slow.json", {
            "output": "interrupted",
            "scenes": [{"name": "quick", "scene": "scenes/m1/m1.obj", "settings": {"eps": 0.05}},
                       {"name": "slow", "scene": "scenes/box_on_floor/box_on_floor.obj",
                        "settings": {"eps": 1e-5, "gather_rays": 1024, "lightmaps": True}}]})
        process = subprocess.Popen([CLI, "batch", manifest, "--progress", "json"], stderr=subprocess.PIPE, text=True)
        log = os.path.join(output, ".logs", "slow.log")
        deadline = time.time() + 60
        while time.time() < deadline and '"phase":"load"' not in read_text(log):
            time.sleep(0.05)
        time.sleep(0.5)  # into the solve, which takes minutes at this Feps
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        self.assertEqual(process.returncode, 130, stderr)
        self.assertTrue(os.path.exists(os.path.join(output, "quick", "batch-stamp.json")), "baked before the Ctrl-C")
        self.assertFalse(os.path.exists(os.path.join(output, "slow")))
        self.assertFalse(os.path.exists(os.path.join(output, "summary.json")))
        self.assertEqual(sorted(os.listdir(output)), [".logs", "quick"], "no staging folder is left")
        self.assertIn("interrupted", stderr.splitlines()[-1])

    def test_a_blend_is_baked_beside_the_original(self):
        folder = os.path.join(self.folder, "blend")
        original = blend_from_example(EXAMPLES, "box_on_floor", folder)
        with open(original, "rb") as f:
            original_bytes = f.read()
        manifest = write_manifest(self.folder, "blend.json", {
            "output": "blend_out", "defaults": {"eps": 0.05},
            "scenes": [{"name": "box_blend", "scene": "blend/box_on_floor.blend",
                        "settings": {"vertex_colors": True, "weighted_links": "emitters"}}]})
        run = batch(manifest)
        self.assertEqual(run.returncode, 0, run.stderr)
        baked = os.path.join(folder, "box_blend.baked.blend")
        self.assertTrue(os.path.isfile(baked))
        with open(original, "rb") as f:
            self.assertEqual(f.read(), original_bytes, "the original is never written")
        (scene,) = summary(os.path.join(self.folder, "blend_out"))["scenes"]
        self.assertEqual(scene["status"], "baked", scene["message"])
        self.assertIn("../blend/box_blend.baked.blend", scene["outputs"])
        with open(os.path.join(self.folder, "blend_out", "box_blend", "stats.json")) as f:
            self.assertEqual(json.load(f)["settings"]["weighted-links"], "emitters", "the panel's setting reached the bake")
        check = subprocess.run(["blender", "-b", "--factory-startup", "-noaudio", baked, "--python-expr",
                                "import bpy, sys; sys.exit(0 if all('Penumbra' in o.data.color_attributes "
                                "for o in bpy.data.objects if o.type == 'MESH') else 1)"],
                               capture_output=True, text=True, timeout=120)
        self.assertEqual(check.returncode, 0, "Blender reads Penumbra's colours in the baked file")
        rerun = batch(manifest)
        self.assertEqual(statuses(os.path.join(self.folder, "blend_out")), {"box_blend": "skipped"}, rerun.stderr)


if __name__ == "__main__":
    sys.exit(unittest.main())
