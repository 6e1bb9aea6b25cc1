"""The scene as the add-on exports it: evaluated meshes in world space and in OBJ's y-up frame,
Principled, Diffuse and Emission materials as Kd and Ke, and one warning for each thing Penumbra
does not simulate."""

import math
import os
import sys
import tempfile
import unittest

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import blender_harness as harness  # noqa: E402


def extract(in_scope=()):
    return harness.addon_module("blender.scene_extract").extract_scene(bpy.context, set(in_scope), {}, {})


def principled(name, base, emission=(0, 0, 0), strength=0.0, metallic=0.0):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    node = material.node_tree.nodes["Principled BSDF"]
    node.inputs["Base Color"].default_value = (*base, 1)
    emission_input = node.inputs.get("Emission Color") or node.inputs["Emission"]
    emission_input.default_value = (*emission, 1)
    node.inputs["Emission Strength"].default_value = strength
    node.inputs["Metallic"].default_value = metallic
    return material


def emission_material(name, colour, strength, front_only):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    output, emission = nodes.new("ShaderNodeOutputMaterial"), nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (*colour, 1)
    emission.inputs["Strength"].default_value = strength
    if front_only:
        geometry, mix = nodes.new("ShaderNodeNewGeometry"), nodes.new("ShaderNodeMixShader")
        links.new(geometry.outputs["Backfacing"], mix.inputs["Fac"])
        links.new(emission.outputs["Emission"], mix.inputs[1])
        links.new(mix.outputs["Shader"], output.inputs["Surface"])
    else:
        links.new(emission.outputs["Emission"], output.inputs["Surface"])
    return material


def with_material(obj, material):
    obj.data.materials.clear()
    obj.data.materials.append(material)
    return obj


def cube(name, location=(0, 0, 0), scale=(1, 1, 1)):
    bpy.ops.mesh.primitive_cube_add(location=location, scale=scale)  # side 2
    obj = bpy.context.active_object
    obj.name = name
    return obj


def lamp(name, kind):
    light_object = bpy.data.objects.new(name, bpy.data.lights.new(name, kind))
    bpy.context.scene.collection.objects.link(light_object)
    return light_object


def material_of(extraction, obj_name):
    surface = extraction.scene.surfaces[extraction.surface_of[obj_name]]
    return extraction.scene.materials[surface.face_materials[0]]


class Export(unittest.TestCase):
    def setUp(self):
        harness.empty_scene()
        with_material(cube("Glow", (5, 0, 0)), emission_material("Glow", (1, 0.5, 0.25), 8.0, True))

    def test_materials_become_kd_and_ke(self):
        with_material(cube("Paint"), principled("Paint", (0.2, 0.4, 0.6), (1, 0.5, 0), 4.0))
        with_material(cube("Matte", (0, 3, 0)), harness.diffuse_material("Matte", (0.3, 0.2, 0.1)))
        with_material(cube("Metal", (0, 6, 0)), principled("Metal", (0.8, 0.8, 0.8), metallic=0.25))
        extraction = extract()
        paint = material_of(extraction, "Paint")
        np.testing.assert_allclose(paint.reflectance, (0.2, 0.4, 0.6), rtol=1e-6)
        np.testing.assert_allclose(paint.emission, (4.0, 2.0, 0.0), rtol=1e-6)
        np.testing.assert_allclose(material_of(extraction, "Matte").reflectance, (0.3, 0.2, 0.1), rtol=1e-6)
        np.testing.assert_allclose(material_of(extraction, "Glow").emission, (8.0, 4.0, 2.0), rtol=1e-6)
        np.testing.assert_allclose(material_of(extraction, "Glow").reflectance, (0, 0, 0))
        np.testing.assert_allclose(material_of(extraction, "Metal").reflectance, (0.6,) * 3, rtol=1e-6)
        self.assertEqual(len([w for w in extraction.scene.warnings if "'Metal'" in w and "Metallic" in w]), 1)

    def test_white_is_clamped_below_one_with_a_warning(self):
        with_material(cube("Snow"), principled("Snow", (1.0, 1.0, 0.5)))
        extraction = extract()
        self.assertEqual(material_of(extraction, "Snow").reflectance, (0.99, 0.99, 0.5))
        self.assertEqual(len([w for w in extraction.scene.warnings if "'Snow'" in w and "clamped" in w]), 1)

    def test_each_unsimulated_thing_is_one_warning_naming_what_it_concerns(self):
        for name, kind in (("Bulb", "POINT"), ("Bulb2", "POINT"), ("Spot", "SPOT"), ("Sun", "SUN")):
            lamp(name, kind)
        world = bpy.data.worlds.new("Sky")
        world.use_nodes = True
        world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
        bpy.context.scene.world = world
        textured = principled("Textured", (0.5, 0.5, 0.5))
        texture = textured.node_tree.nodes.new("ShaderNodeTexImage")
        textured.node_tree.links.new(texture.outputs["Color"],
                                     textured.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
        with_material(cube("Crate"), textured)
        with_material(cube("Lamp", (0, 4, 0)), emission_material("Lamp", (1, 1, 1), 1.0, False))
        shelf = bpy.data.objects.new("Shelf", None)
        shelf.instance_type, shelf.instance_collection = "COLLECTION", bpy.data.collections.new("Books")
        bpy.context.scene.collection.objects.link(shelf)
        warnings = extract().scene.warnings
        for words in (("Point lights", "'Bulb'", "'Bulb2'"), ("Spot lights", "'Spot'"), ("Sun lights", "'Sun'"),
                      ("World lighting", "'Sky'"), ("Image textures", "'Textured'"),
                      ("both sides", "'Lamp'"), ("Instances", "'Shelf'")):
            matching = [w for w in warnings if all(word in w for word in words)]
            self.assertEqual(len(matching), 1, (words, warnings))
        self.assertFalse(any("'Glow'" in w for w in warnings), "Glow emits from its front only")

    def test_meshes_are_evaluated_in_world_space(self):
        obj = cube("Row", (1, 2, 3), (2, 2, 2))  # side 4
        array = obj.modifiers.new("Array", "ARRAY")
        array.count = 3
        extraction = extract()
        surface = extraction.scene.surfaces[extraction.surface_of["Row"]]
        self.assertAlmostEqual(float(face_areas(surface).sum()), 3 * 6 * 16, places=4)
        np.testing.assert_allclose(surface.positions.min(axis=0), (-1, 0, 1), atol=1e-6)
        np.testing.assert_allclose(surface.positions.max(axis=0), (11, 4, 5), atol=1e-6)

    def test_the_obj_is_y_up_and_faces_keep_their_fronts(self):
        obj = cube("Box", (1, 2, 3))
        obj.scale = (-1, 1, 1)  # mirrored: Blender still shows the faces' fronts outside
        extraction = extract()
        with tempfile.TemporaryDirectory() as directory:
            path = os.path.join(directory, "scene.obj")
            harness.addon_module("core.scene_export").write_scene(extraction.scene, path)
            vertices, faces, current = [], {}, None
            for line in open(path):
                words = line.split()
                if words and words[0] == "o":
                    current = words[1]
                elif words and words[0] == "v":
                    vertices.append([float(w) for w in words[1:4]])
                elif words and words[0] == "f":
                    faces.setdefault(current, []).append([int(w.split("/")[0]) - 1 for w in words[1:]])
        vertices = np.array(vertices)
        box = np.array([v for face in faces["Box"] for v in face])
        np.testing.assert_allclose(vertices[box].mean(axis=0), (1, 3, -2), atol=1e-6)  # (x, z, -y)
        centre = vertices[box].mean(axis=0)
        for face in faces["Box"]:
            corners = vertices[face]
            normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
            self.assertGreater(normal @ (corners.mean(axis=0) - centre), 0, "fronts face out")

    def test_polygons_beyond_quads_are_blenders_triangles(self):
        mesh = bpy.data.meshes.new("Hexagon")
        mesh.from_pydata([(math.cos(a), math.sin(a), 0) for a in np.arange(6) * math.pi / 3], [], [range(6)])
        obj = bpy.data.objects.new("Hexagon", mesh)
        bpy.context.scene.collection.objects.link(obj)
        surface = extract().scene.surfaces
        hexagon = next(s for s in surface if s.name == "Hexagon")
        self.assertEqual(list(hexagon.face_sizes), [3, 3, 3, 3])
        self.assertAlmostEqual(float(face_areas(hexagon).sum()), 1.5 * math.sqrt(3), places=5)


def face_areas(surface):
    return harness.addon_module("core.scene_export").face_areas(surface)


if __name__ == "__main__":
    harness.run(Export)
