"""Export to POV-Ray: the bake seen from the scene's camera, rendered by POV-Ray, looks as Blender's
own render of the baked materials from that camera does."""

import os
import sys
import unittest

import bpy
import math
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import blender_harness as harness  # noqa: E402

WIDTH, HEIGHT = 160, 120


def load_png(path):
    image = bpy.data.images.load(path, check_existing=False)
    pixels = harness.image_pixels(image)[:, :, :3]
    bpy.data.images.remove(image)
    return pixels


def blender_render(path):
    """Cycles' picture of the baked emission materials: each pixel is the baked radiosity."""
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.samples, scene.cycles.use_denoising = 16, False
    scene.view_settings.view_transform, scene.view_settings.look = "Standard", "None"
    scene.view_settings.exposure, scene.view_settings.gamma = 0.0, 1.0
    scene.render.image_settings.file_format, scene.render.image_settings.color_depth = "PNG", "8"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return load_png(path)


class PovExport(unittest.TestCase):
    def test_povray_renders_what_blender_shows(self):
        scene = harness.small_scene()
        bpy.context.preferences.addons[harness.ADDON].preferences.povray_executable = harness.ARGUMENTS.povray
        camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        camera.location, camera.rotation_euler = (0.3, -2.6, 1.2), (math.radians(70), 0, math.radians(5))
        camera.data.lens_unit, camera.data.angle = "FOV", math.radians(40)
        scene.collection.objects.link(camera)
        scene.camera = camera
        scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = WIDTH, HEIGHT, 100
        settings = scene.penumbra
        settings.target, settings.resolution = "LIGHTMAPS", 64
        settings.pov_directory, settings.pov_render = harness.scratch_directory(), True
        self.assertEqual(bpy.ops.penumbra.bake(), {"FINISHED"})
        self.assertEqual(bpy.ops.penumbra.export_pov(), {"FINISHED"})
        povray = load_png(os.path.join(settings.pov_directory, "scene.png"))
        self.assertEqual(povray.shape, (HEIGHT, WIDTH, 3))
        blender = blender_render(os.path.join(harness.scratch_directory(), "blender.png"))
        difference = np.abs(povray - blender)
        print(f"|POV-Ray - Blender|: mean {255 * difference.mean():.2f}/255, "
              f"99th percentile {255 * np.percentile(difference, 99):.1f}/255, "
              f"picture mean {255 * blender.mean():.1f}/255")
        self.assertGreater(blender.mean(), 20 / 255, "the picture shows the lit floor")
        self.assertLess(difference.mean(), 2 / 255)
        self.assertLess(np.percentile(difference, 99), 24 / 255)  # edges, anti-aliased differently


if __name__ == "__main__":
    harness.run(PovExport)
