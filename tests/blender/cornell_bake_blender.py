"""A Cornell-like room baked by the add-on into vertex colours and lightmaps, checked against Cycles'
own DIFFUSE bake of the same room: the per-object mean radiosity agrees within 3%, the area light's
conversion included."""

import os
import sys
import unittest

import bpy
import mathutils
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import blender_harness as harness  # noqa: E402

TOLERANCE = 0.03
CYCLES_SAMPLES = 64
CYCLES_RESOLUTION = 64
BAKE_UV_MAP = "CyclesBake"
MESHES = ("Floor", "Ceiling", "BackWall", "RedWall", "GreenWall", "ShortBlock", "TallBlock")


def texel_means_by_area(obj, uv_map, pixels):
    """The object's mean over its surface from a baked image: per triangle, the mean of the texels
    whose whole footprint lies inside it (Cycles leaves texels on edges unbaked and mirrors
    samples near them), weighted by the triangle's area in the world."""
    mesh = obj.data
    mesh.calc_loop_triangles()
    height, width = pixels.shape[:2]
    uvs = np.empty(2 * len(mesh.loops))
    mesh.uv_layers[uv_map].data.foreach_get("uv", uvs)
    uvs = uvs.reshape(-1, 2) * (width, height)
    positions = np.array([obj.matrix_world @ vertex.co for vertex in mesh.vertices])
    corner_vertex = np.array([loop.vertex_index for loop in mesh.loops])
    total, weight = np.zeros(3), 0.0
    for triangle in mesh.loop_triangles:
        loops = list(triangle.loops)
        t = uvs[loops]
        p = positions[corner_vertex[loops]]
        area = 0.5 * np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0]))
        lo = np.maximum(np.floor(t.min(0)).astype(int), 0)
        hi = np.minimum(np.ceil(t.max(0)).astype(int), (width, height))
        xs, ys = np.meshgrid(np.arange(lo[0], hi[0]), np.arange(lo[1], hi[1]))
        texels = np.stack([xs.ravel(), ys.ravel()], axis=1)
        e0, e1 = t[1] - t[0], t[2] - t[0]
        determinant = e0[0] * e1[1] - e0[1] * e1[0]
        inside = np.ones(len(texels), dtype=bool)
        for corner in ((0, 0), (1, 0), (1, 1), (0, 1)):
            d = texels + corner - t[0]
            b1 = (d[:, 0] * e1[1] - d[:, 1] * e1[0]) / determinant
            b2 = (e0[0] * d[:, 1] - e0[1] * d[:, 0]) / determinant
            inside &= (b1 > 1e-9) & (b2 > 1e-9) & (1 - b1 - b2 > 1e-9)
        if inside.any():
            values = pixels[texels[inside, 1], texels[inside, 0], :3]
            total += area * values.mean(axis=0)
            weight += area
    return total / weight


def cycles_reference():
    """Cycles' DIFFUSE bake (direct, indirect, colour: reflected radiosity) of every mesh of the
    room, over UV maps of its own: {object: mean}, and the floor's value under the light."""
    scene = harness.cornell_scene()
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device, cycles.samples, cycles.seed = "CPU", CYCLES_SAMPLES, 0
    cycles.use_adaptive_sampling = cycles.use_denoising = False
    cycles.sample_clamp_direct = cycles.sample_clamp_indirect = 0.0
    cycles.light_sampling_threshold = 0.0
    cycles.max_bounces = cycles.diffuse_bounces = 32
    scene.render.threads_mode, scene.render.threads = "FIXED", 2
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    images = {}
    for name in MESHES:
        obj = bpy.data.objects[name]
        obj.data.uv_layers.active = obj.data.uv_layers.new(name=BAKE_UV_MAP)
        for other in scene.objects:
            other.select_set(other == obj)
        bpy.context.view_layer.objects.active = obj
        bpy.ops.uv.lightmap_pack(PREF_CONTEXT="ALL_FACES", PREF_PACK_IN_ONE=False, PREF_MARGIN_DIV=0.5)
        image = bpy.data.images.new(name + "_cycles", CYCLES_RESOLUTION, CYCLES_RESOLUTION, float_buffer=True)
        nodes = obj.data.materials[0].node_tree.nodes
        node = nodes.new("ShaderNodeTexImage")
        node.image = image
        nodes.active = node
        images[name] = image
    for obj in scene.objects:
        obj.select_set(obj.type == "MESH")
    bpy.ops.object.bake(type="DIFFUSE", pass_filter={"DIRECT", "INDIRECT", "COLOR"}, margin=0,
                        use_clear=True, uv_layer=BAKE_UV_MAP)
    pixels = {name: harness.image_pixels(image) for name, image in images.items()}
    means = {name: texel_means_by_area(bpy.data.objects[name], BAKE_UV_MAP, pixels[name]) for name in MESHES}
    return means, value_at(bpy.data.objects["Floor"], BAKE_UV_MAP, pixels["Floor"], UNDER_LIGHT)


def value_at(obj, uv_map, pixels, point):
    """The mean of the 3 x 3 texels about the world point POINT on OBJ (a grid), found through
    the face that contains it."""
    mesh = obj.data
    local = obj.matrix_world.inverted() @ mathutils.Vector(point)
    for polygon in mesh.polygons:
        corners = [mesh.vertices[mesh.loops[loop].vertex_index].co for loop in polygon.loop_indices]
        xs, ys = [c.x for c in corners], [c.y for c in corners]
        if min(xs) <= local.x <= max(xs) and min(ys) <= local.y <= max(ys):
            uvs = np.array([mesh.uv_layers[uv_map].data[loop].uv[:] for loop in polygon.loop_indices])
            # A grid quad is a rectangle: its UVs interpolate bilinearly from its corners.
            s = (local.x - min(xs)) / (max(xs) - min(xs))
            t = (local.y - min(ys)) / (max(ys) - min(ys))
            order = [int(np.argmin([abs(c.x - x) + abs(c.y - y) for c in corners]))
                     for x, y in ((min(xs), min(ys)), (max(xs), min(ys)), (max(xs), max(ys)), (min(xs), max(ys)))]
            uv = ((1 - s) * (1 - t) * uvs[order[0]] + s * (1 - t) * uvs[order[1]] + s * t * uvs[order[2]]
                  + (1 - s) * t * uvs[order[3]])
            height, width = pixels.shape[:2]
            row, column = int(uv[1] * height), int(uv[0] * width)
            return pixels[row - 1:row + 2, column - 1:column + 2, :3].reshape(-1, 3).mean(axis=0)
    raise AssertionError(f"{point} is not on {obj.name}")


UNDER_LIGHT = (1 / 12, 1 / 12, 0.0)  # the centre of a floor face beside the point below the light
UNDER_BLOCKS = ((0.4, -0.35, 0.0), (-0.35, 0.3, 0.0))


class CornellBake(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.cycles_means, cls.cycles_under_light = cycles_reference()
        scene = harness.cornell_scene()
        cls.directory = harness.scratch_directory()
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(cls.directory, "cornell.blend"))
        settings = scene.penumbra
        settings.target, settings.uv_source, settings.resolution = "BOTH", "LIGHTMAP_PACK", 64
        # The settings farthest inside the tolerance (the defaults: 2.7%; docs/blender.md).
        settings.oracle, settings.eps, settings.samples = "ceb", 0.01, 32
        cls.outcome = bpy.ops.penumbra.bake()

    def test_bake_finishes(self):
        self.assertEqual(self.outcome, {"FINISHED"})

    def test_colour_attribute_is_float_linear_and_finite_on_every_corner(self):
        for name in MESHES:
            mesh = bpy.data.objects[name].data
            attribute = mesh.color_attributes.get("Penumbra")
            self.assertIsNotNone(attribute, name)
            self.assertEqual((attribute.data_type, attribute.domain), ("FLOAT_COLOR", "CORNER"), name)
            values = np.empty(4 * len(mesh.loops), dtype=np.float32)
            attribute.data.foreach_get("color", values)  # 'color' is linear, 'color_srgb' display
            self.assertTrue(np.isfinite(values).all(), name)
            self.assertTrue((values >= 0).all(), name)

    def test_lightmaps_are_float_linear_finite_and_saved_beside_the_blend(self):
        for name in MESHES:
            result = bpy.data.objects[name].penumbra_result
            image = result.image
            self.assertIsNotNone(image, name)
            self.assertEqual(image.name, name + "_penumbra")
            self.assertTrue(image.is_float, name)
            self.assertIn(image.colorspace_settings.name, ("Linear", "Linear Rec.709"))
            self.assertEqual(tuple(image.size), (64, 64))
            self.assertTrue(np.isfinite(harness.image_pixels(image)).all(), name)
            self.assertTrue(os.path.isfile(bpy.path.abspath(image.filepath)), image.filepath)
            self.assertTrue(image.filepath.startswith("//"), "saved relative to the .blend")

    def test_each_object_shows_its_bake_through_object_linked_slots(self):
        for name in MESHES:
            obj = bpy.data.objects[name]
            self.assertEqual(obj.data.materials[0].name, name, "the mesh keeps its own material")
            slot = obj.material_slots[0]
            self.assertEqual(slot.link, "OBJECT")
            nodes = {node.type for node in slot.material.node_tree.nodes}
            self.assertTrue({"UVMAP", "TEX_IMAGE", "EMISSION"} <= nodes, nodes)

    def test_floor_is_brighter_under_the_light_than_under_the_blocks(self):
        floor = bpy.data.objects["Floor"]
        lightmap = harness.image_pixels(floor.penumbra_result.image)
        under_light = value_at(floor, "Lightmap", lightmap, UNDER_LIGHT)
        reference = self.cycles_under_light
        np.testing.assert_allclose(under_light, reference, rtol=0.05)
        for point in UNDER_BLOCKS:
            self.assertTrue((value_at(floor, "Lightmap", lightmap, point) < 0.01 * under_light).all(), point)
        corners = self.corner_values(floor)
        positions = self.corner_positions(floor)
        near_light = corners[np.linalg.norm(positions[:, :2], axis=1) < 1e-6]
        self.assertGreater(len(near_light), 0)
        np.testing.assert_allclose(near_light, np.broadcast_to(reference, near_light.shape), rtol=0.05)
        for point in UNDER_BLOCKS:
            near = corners[np.linalg.norm(positions[:, :2] - point[:2], axis=1) < 0.1]
            self.assertGreater(len(near), 0)
            self.assertTrue((near < 0.01 * near_light.min()).all(), point)

    @staticmethod
    def corner_values(obj):
        attribute = obj.data.color_attributes["Penumbra"]
        values = np.empty(4 * len(obj.data.loops), dtype=np.float32)
        attribute.data.foreach_get("color", values)
        return values.reshape(-1, 4)[:, :3]

    @staticmethod
    def corner_positions(obj):
        return np.array([obj.matrix_world @ obj.data.vertices[loop.vertex_index].co for loop in obj.data.loops])

    def test_mean_radiosity_agrees_with_cycles(self):
        for name in MESHES:
            reference = self.cycles_means[name]
            result = bpy.data.objects[name].penumbra_result
            np.testing.assert_allclose(np.array(result.mean_radiosity), reference, rtol=TOLERANCE, err_msg=name)
            lightmap = texel_means_by_area(bpy.data.objects[name], result.uv_map,
                                           harness.image_pixels(result.image))
            print(f"{name}: Cycles {np.round(reference, 5)}, Penumbra / Cycles: mean "
                  f"{np.round(np.array(result.mean_radiosity) / reference, 3)}, lightmap {np.round(lightmap / reference, 3)}")
            np.testing.assert_allclose(lightmap, reference, rtol=TOLERANCE, err_msg=name)


if __name__ == "__main__":
    harness.run(CornellBake)
