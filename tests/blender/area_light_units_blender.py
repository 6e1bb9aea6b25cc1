"""Cycles' area lights against the add-on's conversion: every shape, turned and unevenly scaled,
lights a floor patch in Cycles' DIFFUSE bake as the exported emitter polygon does by Lambert's
exact point-to-polygon form factor (Ke from the measured conversion, Ke x A = P / 4)."""

import math
import os
import sys
import unittest

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import blender_harness as harness  # noqa: E402

REFLECTANCE = 0.5
PATCH = 0.2        # side of the floor patch below the light, at distance HEIGHT
HEIGHT = 1.0
TEXELS = 8
SHAPES = (("SQUARE", 0.5, 0.5), ("RECTANGLE", 0.6, 0.3), ("DISK", 0.5, 0.5), ("ELLIPSE", 0.6, 0.3))


def point_to_polygon(point, normal, corners):
    """Lambert's contour integral: the form factor from a point to a polygon above its plane."""
    total = 0.0
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        ra, rb = a - point, b - point
        cross = np.cross(ra, rb)
        norm = np.linalg.norm(cross)
        if norm > 0:
            total += math.atan2(norm, ra @ rb) * (normal @ cross) / norm
    return abs(total) / (2 * math.pi)


def outline(surface):
    """The emitter's outline: its quad, or the rim of the fan (every fan's second corner)."""
    if len(surface.face_sizes) == 1:
        return surface.positions[surface.face_vertices]
    return surface.positions[surface.face_vertices.reshape(-1, 3)[:, 1]]


def baked_floor(light_object):
    """Cycles' bake of the floor patch's reflected radiosity, TEXELS x TEXELS, direct light only."""
    scene = bpy.context.scene
    half = 0.5 * PATCH
    floor = harness.mesh_object("Patch", [(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)],
                                [(0, 1, 2, 3)], (REFLECTANCE,) * 3)
    uvs = floor.data.uv_layers.new(name="Bake")
    for loop, uv in zip(floor.data.loops, ((0, 0), (1, 0), (1, 1), (0, 1))):
        uvs.data[loop.index].uv = uv
    image = bpy.data.images.new("Patch", TEXELS, TEXELS, float_buffer=True)
    nodes = floor.data.materials[0].node_tree.nodes
    node = nodes.new("ShaderNodeTexImage")
    node.image = image
    nodes.active = node
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.samples, cycles.seed, cycles.max_bounces = 512, 0, 0
    cycles.use_adaptive_sampling = cycles.use_denoising = False
    cycles.sample_clamp_direct = cycles.sample_clamp_indirect = 0.0
    cycles.light_sampling_threshold = 0.0
    for obj in scene.objects:
        obj.select_set(obj == floor)
    bpy.context.view_layer.objects.active = floor
    bpy.ops.object.bake(type="DIFFUSE", pass_filter={"DIRECT", "COLOR"}, margin=0, use_clear=True, uv_layer="Bake")
    texel_centres = [np.array([-half + (i + 0.5) * PATCH / TEXELS, -half + (j + 0.5) * PATCH / TEXELS, 0.0])
                     for j in range(TEXELS) for i in range(TEXELS)]
    return harness.image_pixels(image)[:, :, :3].reshape(-1, 3), texel_centres


class AreaLightUnits(unittest.TestCase):
    def test_each_shape_emits_what_cycles_emits(self):
        extract = harness.addon_module("blender.scene_extract")
        for shape, size, size_y in SHAPES:
            with self.subTest(shape=shape):
                scene = harness.empty_scene()
                light = bpy.data.lights.new("Light", "AREA")
                light.shape, light.size, light.size_y, light.energy = shape, size, size_y, 3.0
                light.color = (1.0, 0.6, 0.3)
                light_object = bpy.data.objects.new("Light", light)
                light_object.location = (0.05, -0.03, HEIGHT)
                light_object.rotation_euler = (0.0, 0.0, math.radians(30))
                light_object.scale = (1.5, 0.7, 1.0)
                scene.collection.objects.link(light_object)
                bpy.context.view_layer.update()
                extraction = extract.SceneExtraction()
                extraction.add_light(light_object)
                emitter = extraction.scene.surfaces[0]
                exitance = np.array(extraction.scene.materials[0].emission)
                baked, points = baked_floor(light_object)
                up = np.array([0.0, 0.0, 1.0])
                exact = np.array([REFLECTANCE * exitance * point_to_polygon(p, up, outline(emitter)) for p in points])
                ratio = baked.mean(axis=0) / exact.mean(axis=0)
                print(f"{shape}: Cycles / (rho Ke F) = {np.round(ratio, 4)}")
                np.testing.assert_allclose(ratio, 1.0, atol=0.005)


if __name__ == "__main__":
    harness.run(AreaLightUnits)
