"""The Blender add-on's bpy-free core against the real command line: scene export, the penumbra
process (progress, errors, cancel), reading results, lightmap sizes and the EXR writer."""
import math
import os
import sys
import tempfile
import time
import unittest

import numpy as np
import OpenImageIO as oiio

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
sys.path.insert(0, os.path.join(SOURCE, "blender_addon"))

from core import exr, lightmap_sizes, penumbra_process, results, scene_export  # noqa: E402
from core.pov_scene import camera_block  # noqa: E402
from core.scene_export import ExportScene, Material, Surface  # noqa: E402

PARALLEL_UNIT_SQUARES = 0.199824895698  # form factor, distance 1 (reference-data.md, M1)


def square(name, centre, size, material, uvs=None):
    """A horizontal square in Blender's frame (z up), front facing +z."""
    h = 0.5 * size
    corners = np.array([[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]], dtype=float) + centre
    return Surface(name, corners, np.array([4]), np.arange(4), np.array([material]), uvs)


def floor_under_light(light_size=1.0, power=4.0, uvs=None, floor_name="My Floor"):
    """A grey unit floor at z = 0 and a square area light at z = 1 emitting down onto it."""
    scene = ExportScene()
    grey = scene.add_material(Material("grey", (0.5, 0.5, 0.5), (0.0, 0.0, 0.0)))
    scene.surfaces.append(square(floor_name, (0, 0, 0), 1.0, grey, uvs))
    light_matrix = np.eye(4)
    light_matrix[2, 3] = 1.0
    scene_export.add_area_light(scene, "Light", "SQUARE", light_size, light_size, light_matrix,
                                (1.0, 1.0, 1.0), power)
    return scene


def bake(scene, directory, *extra, resolution=None, eps=0.01, oracle="ceb", weighted_links="all"):
    obj = os.path.join(directory, "scene.obj")
    written = scene_export.write_scene(scene, obj)
    out = os.path.join(directory, "out")
    options = penumbra_process.BakeOptions(oracle=oracle, eps=eps, weighted_links=weighted_links, vertex_colors=True,
                                           lightmaps=resolution is not None,
                                           lightmap_resolution=resolution or 512, threads=2)
    process = penumbra_process.PenumbraProcess(penumbra_process.bake_command(CLI, obj, out, options) + list(extra))
    return process, process.wait(), out, written


def point_to_polygon(point, normal, corners):
    """Lambert's contour integral: the form factor from a point to a polygon above its plane."""
    total = 0.0
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        cross = np.cross(a - point, b - point)
        norm = np.linalg.norm(cross)
        total += math.atan2(norm, (a - point) @ (b - point)) * (normal @ cross) / norm
    return abs(total) / (2 * math.pi)


def read_exr(path):
    image = oiio.ImageInput.open(path)
    pixels = image.read_image(format="float")
    image.close()
    return np.asarray(pixels)[::-1, :, :3]  # row 0 at the bottom, as Blender holds it


class AreaLights(unittest.TestCase):
    def test_round_lights_keep_the_ellipse_area(self):
        for shape, size, size_y in (("DISK", 0.6, 0.0), ("ELLIPSE", 0.8, 0.3)):
            corners = scene_export.area_light_polygon(shape, size, size_y)
            b = size if shape == "DISK" else size_y
            area = np.linalg.norm(scene_export.polygon_area_vector(corners))
            self.assertAlmostEqual(area, math.pi * size * b / 4, places=12)

    def test_the_polygon_faces_where_the_light_shines(self):
        rotation = np.eye(4)
        rotation[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # local -z turned to +y
        for shape in scene_export.AREA_LIGHT_SHAPES:
            for mirror in (1.0, -1.0):
                matrix = rotation @ np.diag([mirror, 2.0, 1.0, 1.0])
                scene = ExportScene()
                scene_export.add_area_light(scene, "L", shape, 0.5, 0.25, matrix, (1, 1, 1), 1.0)
                surface = scene.surfaces[0]
                for face, start in enumerate(np.cumsum(surface.face_sizes) - surface.face_sizes):
                    corners = surface.positions[surface.face_vertices[start:start + surface.face_sizes[face]]]
                    normal = scene_export.polygon_area_vector(corners)
                    self.assertGreater(normal[1], 0, (shape, mirror))
                    self.assertAlmostEqual(normal[0], 0, places=12)

    def test_a_scaled_light_keeps_its_power(self):
        matrix = np.diag([3.0, 0.5, 1.0, 1.0])
        scene = ExportScene()
        scene_export.add_area_light(scene, "L", "RECTANGLE", 0.4, 0.2, matrix, (1.0, 0.5, 0.25), 8.0)
        area = float(scene_export.face_areas(scene.surfaces[0]).sum())
        self.assertAlmostEqual(area, 0.4 * 3.0 * 0.2 * 0.5, places=12)
        exitance = np.array(scene.materials[0].emission)
        # The measured conversion (tests/blender/area_light_units_blender.py): Ke x A = P / 4.
        np.testing.assert_allclose(exitance * area, np.array([1.0, 0.5, 0.25]) * 8.0 / 4, rtol=1e-12)


class Export(unittest.TestCase):
    def test_names_become_safe_and_unique(self):
        self.assertEqual(scene_export.safe_names(["a b", "a_b", "A_B", "c#d", ""]),
                         ["a_b", "a_b_2", "A_B_3", "c_d", "unnamed"])

    def test_base_colours_of_one_or_more_are_clamped_with_a_warning(self):
        warnings = []
        self.assertEqual(scene_export.clamped_reflectance((1.2, 0.5, -0.1), "Paint", warnings),
                         (scene_export.MAX_REFLECTANCE, 0.5, 0.0))
        self.assertEqual(len(warnings), 1)
        self.assertIn("'Paint'", warnings[0])
        self.assertEqual(scene_export.clamped_reflectance((0.2, 0.5, 0.7), "Fine", warnings), (0.2, 0.5, 0.7))
        self.assertEqual(len(warnings), 1)

    def test_a_scene_emits_only_through_faces_with_area(self):
        scene = floor_under_light()
        self.assertTrue(scene.emits())
        scene.surfaces[1].positions[:] = scene.surfaces[1].positions[0]  # the light shrunk to a point
        self.assertFalse(scene.emits())


class Baking(unittest.TestCase):
    def test_floor_under_a_light_matches_the_exact_form_factor(self):
        with tempfile.TemporaryDirectory() as d:
            process, code, out, written = bake(floor_under_light(power=4.0), d)
            self.assertEqual(code, 0, process.failure(code))
            self.assertTrue(process.progress.finished)
            self.assertEqual(process.progress.fraction, 1.0)
            means = results.object_means(results.read_json(os.path.join(out, "stats.json")))
            floor = means[written.object_names[0]]
            # Ke = P / (4 A) = 1; mean floor radiosity = rho Ke F (equal areas).
            np.testing.assert_allclose(floor, [0.5 * PARALLEL_UNIT_SQUARES] * 3, rtol=0.01)
            meshes = results.read_gltf_meshes(os.path.join(out, "mesh.gltf"), penumbra_process.DISPLAY_EXPOSURE)
            adaptive = meshes[written.object_names[0]]
            np.testing.assert_allclose(adaptive.positions[:, 2], 0.0, atol=1e-7)  # back in Blender's frame
            corners = adaptive.positions[adaptive.triangles]
            areas = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
            self.assertAlmostEqual(areas.sum(), 1.0, places=5)
            normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
            self.assertTrue((normals[:, 2] > 0).all(), "adaptive triangles face up, as the floor")
            light = np.array([[-0.5, -0.5, 1], [0.5, -0.5, 1], [0.5, 0.5, 1], [-0.5, 0.5, 1]])
            exact = [0.5 * point_to_polygon(p, np.array([0, 0, 1.0]), light) for p in adaptive.positions]
            np.testing.assert_allclose(adaptive.radiosity, np.repeat(np.array(exact)[:, None], 3, axis=1),
                                       rtol=0.01)

    def test_the_panels_weighted_links_reach_the_bake(self):
        for choice in ("emitters", "all"):
            with tempfile.TemporaryDirectory() as d:
                process, code, out, _ = bake(floor_under_light(), d, oracle="tebw", weighted_links=choice)
                self.assertEqual(code, 0, process.failure(code))
                self.assertEqual(results.read_json(os.path.join(out, "stats.json"))["settings"]["weighted-links"], choice)

    def test_an_error_names_the_object_not_the_obj_line(self):
        scene = floor_under_light(floor_name="Broken one")
        scene.surfaces[0].positions[2, 0] = float("nan")
        with tempfile.TemporaryDirectory() as d:
            process, code, _, written = bake(scene, d)
            self.assertEqual(code, 3)
            message = written.explain(process.failure(code), scene)
            self.assertIn("object 'Broken one'", message)
            self.assertNotIn(".obj:", message)

    def test_nothing_to_bake_says_so(self):
        scene = floor_under_light()
        scene.materials[1].emission = (0.0, 0.0, 0.0)
        self.assertFalse(scene.emits())
        with tempfile.TemporaryDirectory() as d:
            process, code, _, _ = bake(scene, d)
            self.assertEqual(code, 4)
            self.assertIn("nothing to bake", process.failure(code))

    def test_cancel_stops_the_bake_and_writes_nothing(self):
        with tempfile.TemporaryDirectory() as d:
            obj = os.path.join(d, "scene.obj")
            scene_export.write_scene(floor_under_light(light_size=0.3), obj)
            out = os.path.join(d, "out")
            options = penumbra_process.BakeOptions(oracle="ceb", eps=1e-6, threads=1)
            process = penumbra_process.PenumbraProcess(penumbra_process.bake_command(CLI, obj, out, options))
            while process.poll() is None and process.progress.phase == "starting":
                time.sleep(0.01)
            self.assertIsNone(process.poll(), "the bake ended before it could be cancelled")
            code = process.cancel()
            self.assertEqual(code, 130)
            self.assertIn("cancelled", process.failure(code))
            self.assertFalse(os.path.exists(out))

    def test_missing_executables_are_named(self):
        with self.assertRaises(penumbra_process.PenumbraError) as raised:
            penumbra_process.find_executable("/no/such/penumbra", "/nowhere")
        self.assertIn("/no/such/penumbra", str(raised.exception))
        path = os.environ["PATH"]
        try:
            os.environ["PATH"] = "/nonexistent"
            with self.assertRaises(penumbra_process.PenumbraError) as raised:
                penumbra_process.find_executable("", "/addon")
            self.assertIn("/addon/penumbra", str(raised.exception))
        finally:
            os.environ["PATH"] = path
        self.assertEqual(penumbra_process.find_executable(CLI, "/nowhere"), os.path.abspath(CLI))


class Lightmaps(unittest.TestCase):
    UVS = np.array([[0.05, 0.05], [0.95, 0.05], [0.95, 0.95], [0.05, 0.95]])

    def test_a_smaller_lightmap_is_the_corner_of_a_larger_one(self):
        side, resolution = 32, 64
        with tempfile.TemporaryDirectory() as small, tempfile.TemporaryDirectory() as large:
            _, code, out_small, names = bake(floor_under_light(uvs=self.UVS), small, resolution=side)
            self.assertEqual(code, 0)
            scaled = self.UVS * lightmap_sizes.uv_scale(side, resolution)
            _, code, out_large, _ = bake(floor_under_light(uvs=scaled), large, resolution=resolution)
            self.assertEqual(code, 0)
            own = results.read_lightmaps(os.path.join(out_small, "scene_lightmapped.obj"))[names.object_names[0]]
            corner = results.read_lightmaps(os.path.join(out_large, "scene_lightmapped.obj"))[names.object_names[0]]
            self.assertTrue(results.baked_over(own, self.UVS))
            self.assertTrue(results.baked_over(corner, scaled))
            expected = read_exr(own.file)
            self.assertEqual(expected.shape[:2], (side, side))
            cropped = lightmap_sizes.crop(read_exr(corner.file), side)
            inner = (slice(3, side - 3), slice(3, side - 3))  # texels the floor covers
            np.testing.assert_allclose(cropped[inner], expected[inner], rtol=1e-4)

    def test_overlapping_uvs_are_not_baked_over(self):
        overlapping = np.vstack([self.UVS, self.UVS])
        scene = ExportScene()
        grey = scene.add_material(Material("grey", (0.5, 0.5, 0.5), (0.0, 0.0, 0.0)))
        two = square("Two", (0, 0, 0), 1.0, grey)
        two.positions = np.vstack([two.positions, two.positions + [2, 0, 0]])
        two.face_sizes, two.face_vertices = np.array([4, 4]), np.arange(8)
        two.face_materials, two.corner_uvs = np.array([grey, grey]), overlapping
        scene.surfaces.append(two)
        light = np.eye(4)
        light[:3, 3] = (1, 0, 1)
        scene_export.add_area_light(scene, "Light", "SQUARE", 1.0, 1.0, light, (1, 1, 1), 4.0)
        with tempfile.TemporaryDirectory() as d:
            process, code, out, written = bake(scene, d, resolution=32)
            self.assertEqual(code, 0)
            lightmap = results.read_lightmaps(os.path.join(out, "scene_lightmapped.obj"))[written.object_names[0]]
            self.assertFalse(results.baked_over(lightmap, overlapping))
            self.assertTrue(any("overlapping" in warning for warning in process.progress.warnings))

    def test_density_gives_penumbras_side(self):
        self.assertEqual(lightmap_sizes.side_for_density(10.0, 4.0, 0.25), 40)  # 10 x sqrt(16)
        self.assertEqual(lightmap_sizes.side_for_density(1.0, 1.0, 1.0), lightmap_sizes.MIN_SIDE)


class ExrWriter(unittest.TestCase):
    def test_openimageio_reads_back_the_same_floats(self):
        rng = np.random.default_rng(7)
        pixels = rng.uniform(0, 50, size=(5, 7, 4)).astype(np.float32)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "t.exr")
            exr.write_rgb_exr(path, pixels)
            image = oiio.ImageInput.open(path)
            self.assertIsNotNone(image, oiio.geterror())
            spec = image.spec()
            self.assertEqual((spec.width, spec.height, spec.nchannels), (7, 5, 3))
            self.assertEqual(spec.format, oiio.FLOAT)
            self.assertEqual(list(spec.channelnames), ["R", "G", "B"])
            read = np.asarray(image.read_image(format="float"))
            image.close()
            np.testing.assert_array_equal(read[::-1], pixels[:, :, :3])


class Pov(unittest.TestCase):
    def test_camera_is_in_povrays_left_handed_frame(self):
        # Blender (0,-3,1) looking +y with z up is OBJ (0,1,3) looking -z, POV <0,1,-3> looking +z.
        block = camera_block((0, -3, 1), (0, 1, 0), (0, 0, 1), 90.0, 2.0)
        self.assertIn("location <0,1,-3>", block)
        self.assertIn("look_at <0,1,-2>", block)
        self.assertIn("sky <0,1,0>", block)
        self.assertIn("direction <0,0,0.5>", block)  # 1 / (2 tan 45 degrees)
        self.assertIn("right <2,0,0>", block)


if __name__ == "__main__":
    unittest.main()
