"""What a bake does to the scene and how it is taken back: undo, Clear, rebaking, cancelling, and
the messages for a missing executable, a scene without light and a missing UV map."""

import os
import sys
import time
import unittest

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import blender_harness as harness  # noqa: E402


def bake(**settings):
    for name, value in settings.items():
        setattr(bpy.context.scene.penumbra, name, value)
    return bpy.ops.penumbra.bake("EXEC_DEFAULT", True)  # True: an undo step, as from the panel


class Lifecycle(unittest.TestCase):
    def setUp(self):
        harness.set_penumbra(harness.ARGUMENTS.penumbra)
        harness.small_scene()
        self.before = harness.scene_state()

    def baked_objects(self):
        return [obj for obj in bpy.data.objects if obj.penumbra_result.baked]

    def test_undo_after_a_bake_restores_the_scene(self):
        bpy.ops.ed.undo_push(message="before the bake")
        self.assertEqual(bake(target="BOTH"), {"FINISHED"})
        self.assertNotEqual(harness.scene_state(), self.before)
        bpy.ops.ed.undo()
        self.assertEqual(harness.scene_state(), self.before)

    def test_clear_restores_the_scene(self):
        bake(target="BOTH")
        self.assertEqual(sorted(obj.name for obj in self.baked_objects()), ["Block", "Floor"])
        self.assertEqual(bpy.ops.penumbra.clear(), {"FINISHED"})
        self.assertEqual(harness.scene_state(), self.before)

    def test_rebaking_replaces_the_results(self):
        bake(target="BOTH")
        first = harness.scene_state()
        bake(target="BOTH")
        self.assertEqual(harness.scene_state(), first, "a second bake adds nothing")
        self.assertEqual(sorted(image.name for image in bpy.data.images), ["Block_penumbra", "Floor_penumbra"])
        bpy.ops.penumbra.clear()
        self.assertEqual(harness.scene_state(), self.before)

    def test_vertex_colours_on_new_objects_holding_the_adaptive_mesh(self):
        bake(target="VERTEX_COLORS", vertex_color_destination="ADAPTIVE")
        for name in ("Floor", "Block"):
            original, holder = bpy.data.objects[name], bpy.data.objects[name + "_penumbra"]
            self.assertTrue(original.hide_get() and original.hide_render)
            self.assertIn(holder.name, bpy.data.collections["Penumbra"].objects)
            attribute = holder.data.color_attributes["Penumbra"]
            self.assertEqual((attribute.data_type, attribute.domain), ("FLOAT_COLOR", "POINT"))
            self.assertGreater(len(holder.data.polygons), len(original.data.polygons), "adaptive: finer")
            self.assertNotIn("Penumbra", original.data.color_attributes)
        bpy.ops.penumbra.clear()
        self.assertEqual(harness.scene_state(), self.before)

    def test_lightmaps_are_saved_beside_the_blend_or_packed(self):
        directory = harness.scratch_directory()
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(directory, "room.blend"))
        bake(target="LIGHTMAPS", image_storage="PACK")
        floor = bpy.data.objects["Floor"].penumbra_result.image
        self.assertIsNotNone(floor.packed_file)
        self.assertFalse(os.path.exists(os.path.join(directory, "room_penumbra", "Floor_penumbra.exr")))
        packed = harness.image_pixels(floor)
        bake(image_storage="SAVE")
        floor = bpy.data.objects["Floor"].penumbra_result.image
        self.assertIsNone(floor.packed_file)
        self.assertEqual(floor.filepath, "//room_penumbra/Floor_penumbra.exr")
        np.testing.assert_array_equal(harness.image_pixels(floor), packed)

    def test_a_shared_mesh_gets_its_vertex_colours_on_new_objects(self):
        twin = bpy.data.objects.new("Twin", bpy.data.objects["Block"].data)  # a linked duplicate
        twin.location = (-0.5, -0.4, 0.0)
        bpy.context.scene.collection.objects.link(twin)
        self.before = harness.scene_state()
        bake(target="VERTEX_COLORS")
        self.assertNotIn("Penumbra", twin.data.color_attributes, "one attribute cannot hold two objects' light")
        for name in ("Block", "Twin"):
            self.assertIn(name + "_penumbra", bpy.data.objects)
        self.assertIn("Penumbra", bpy.data.objects["Floor"].data.color_attributes)
        bpy.ops.penumbra.clear()
        self.assertEqual(harness.scene_state(), self.before)

    def test_an_object_can_ask_for_its_own_lightmap_size(self):
        floor = bpy.data.objects["Floor"]
        floor.penumbra.override_size, floor.penumbra.resolution = True, 64
        bake(target="LIGHTMAPS", resolution=16)
        self.assertEqual(tuple(floor.penumbra_result.image.size), (64, 64))
        block = bpy.data.objects["Block"]
        self.assertEqual(tuple(block.penumbra_result.image.size), (16, 16))
        pixels = harness.image_pixels(block.penumbra_result.image)
        self.assertTrue(np.isfinite(pixels).all())
        # The block's corner of the 64-texel bake holds its light, not the fill of empty texels.
        self.assertGreater(pixels[:, :, :3].max(), 2 * np.array(block.penumbra_result.mean_radiosity).min())

    def test_cancel_mid_bake_leaves_the_scene_as_it_was(self):
        scene = bpy.context.scene
        scene.penumbra.target, scene.penumbra.eps = "BOTH", 1e-6  # slow enough to catch
        self.before = harness.scene_state()
        session = harness.addon_module("blender.bake_session").BakeSession(bpy.context)
        self.assertIn("Lightmap", bpy.data.objects["Floor"].data.uv_layers, "the map is made before the run")
        while session.poll() is None and session.progress.phase == "starting":
            time.sleep(0.01)
        self.assertIsNone(session.poll(), "the bake ended before it could be cancelled")
        self.assertEqual(session.cancel(), 130, "Penumbra's exit status when interrupted")
        self.assertEqual(harness.scene_state(), self.before)
        self.assertFalse(os.path.exists(session.job_directory))

    def test_a_missing_executable_is_named(self):
        harness.set_penumbra("/no/such/penumbra")
        with self.assertRaises(RuntimeError) as raised:
            bake()
        self.assertIn("/no/such/penumbra", str(raised.exception))
        self.assertIn("does not exist", str(raised.exception))
        harness.set_penumbra("")
        path = os.environ["PATH"]
        os.environ["PATH"] = "/nonexistent"
        try:
            with self.assertRaises(RuntimeError) as raised:
                bake()
        finally:
            os.environ["PATH"] = path
        self.assertIn("No Penumbra executable", str(raised.exception))
        self.assertEqual(harness.scene_state(), self.before)

    def test_a_scene_without_emitters_says_so(self):
        light = bpy.data.objects["Light"]
        light.data.type = "POINT"
        self.before = harness.scene_state()
        with self.assertRaises(RuntimeError) as raised:
            bake(target="BOTH")
        self.assertIn("Nothing emits light", str(raised.exception))
        self.assertEqual(harness.scene_state(), self.before)

    def test_a_missing_uv_map_is_named_with_its_object(self):
        with self.assertRaises(RuntimeError) as raised:
            bake(target="LIGHTMAPS", uv_source="EXISTING", uv_map="Baked")
        self.assertRegex(str(raised.exception), r"object '(Floor|Block)' has no UV map 'Baked'")
        self.assertEqual(harness.scene_state(), self.before)


if __name__ == "__main__":
    harness.run(Lifecycle)
