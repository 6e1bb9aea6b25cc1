"""Shared by the Blender tests: installs the add-on from its zip, builds test scenes in bpy, compares
scene states, and runs unittest cases so that any failure exits Blender with status 1.

    blender -b --factory-startup -noaudio --python tests/blender/NAME_blender.py -- \
        --addon penumbra-blender-addon.zip --penumbra path/to/penumbra [--povray povray]
"""

import argparse
import math
import os
import shutil
import sys
import tempfile
import unittest

import addon_utils
import bpy
import numpy as np

ADDON = "penumbra"
WHITE = (0.725, 0.71, 0.68)
RED = (0.63, 0.065, 0.05)
GREEN = (0.14, 0.45, 0.091)


def arguments():
    parser = argparse.ArgumentParser()
    parser.add_argument("--addon", required=True, help="the add-on zip made by scripts/build_addon.sh")
    parser.add_argument("--penumbra", required=True, help="the penumbra executable")
    parser.add_argument("--povray", default="povray", help="the POV-Ray executable")
    return parser.parse_known_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])[0]


ARGUMENTS = arguments()


def install_addon():
    """Installs the zip into the user scripts folder (BLENDER_USER_SCRIPTS) and enables it."""
    if not os.environ.get("BLENDER_USER_SCRIPTS"):
        raise RuntimeError("set BLENDER_USER_SCRIPTS to a scratch folder: the add-on is installed there")
    bpy.ops.preferences.addon_install(filepath=os.path.abspath(ARGUMENTS.addon), overwrite=True)
    addon_utils.enable(ADDON, default_set=True, handle_error=lambda error: (_ for _ in ()).throw(error))
    set_penumbra(ARGUMENTS.penumbra)


def addon_module(name):
    """A module of the installed add-on, e.g. 'core.scene_export'."""
    return sys.modules[f"{ADDON}.{name}"]


def set_penumbra(path):
    bpy.context.preferences.addons[ADDON].preferences.penumbra_executable = path


def empty_scene():
    """Removes every object and data-block the tests make, keeping the add-on and its preferences."""
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.lights, bpy.data.materials,
                       bpy.data.images, bpy.data.cameras, bpy.data.collections):
        for block in list(collection):
            collection.remove(block)
    scene = bpy.context.scene
    scene.world = None
    for setting in scene.penumbra.bl_rna.properties.keys():
        scene.penumbra.property_unset(setting)
    return scene


def diffuse_material(name, colour):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    output = nodes.new("ShaderNodeOutputMaterial")
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*colour, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0  # Lambert, as Penumbra
    links.new(diffuse.outputs["BSDF"], output.inputs["Surface"])
    return material


def mesh_object(name, vertices, faces, colour):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    mesh.validate()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    mesh.materials.append(diffuse_material(name, colour))  # its own, so that Cycles bakes it alone
    return obj


def grid_quad(name, corner, u, v, cells, colour):
    """A planar grid of CELLS x CELLS quads from CORNER along U and V; its front faces along U x V."""
    corner, u, v = (np.array(x, dtype=float) for x in (corner, u, v))
    vertices = [tuple(corner + u * i / cells + v * j / cells) for j in range(cells + 1) for i in range(cells + 1)]
    row = cells + 1
    faces = [(j * row + i, j * row + i + 1, (j + 1) * row + i + 1, (j + 1) * row + i)
             for j in range(cells) for i in range(cells)]
    return mesh_object(name, vertices, faces, colour)


def block(name, centre, size, angle_degrees, colour):
    """A box standing on the floor, its four sides and top facing out (no bottom, as in Cornell's)."""
    sx, sy, sz = (0.5 * s for s in size)
    turn = math.radians(angle_degrees)
    c, s = math.cos(turn), math.sin(turn)
    corners = [(-sx, -sy), (sx, -sy), (sx, sy), (-sx, sy)]
    vertices = [(centre[0] + c * x - s * y, centre[1] + s * x + c * y, z) for z in (0.0, 2 * sz)
                for x, y in corners]
    faces = [(4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    return mesh_object(name, vertices, faces, colour)


# The light hangs 2 cm below the ceiling. It is small because in Penumbra it is a surface, which
# shades the ceiling behind it from the bright floor below, and in Cycles it is not.
LIGHT_SIZE = 0.1
LIGHT_POWER = 1.0  # watts: Ke = P / (4 A) = 25
LIGHT_HEIGHT = 1.98
SHORT_BLOCK = dict(centre=(0.4, -0.35), size=(0.55, 0.55, 0.6), angle=17)
TALL_BLOCK = dict(centre=(-0.35, 0.3), size=(0.55, 0.55, 1.2), angle=-20)


def cornell_scene():
    """A 2 m Cornell-like room open towards -y: white floor, ceiling and back wall, red left and green
    right walls, two white blocks, and a square area light under the ceiling."""
    scene = empty_scene()
    grid_quad("Floor", (-1, -1, 0), (2, 0, 0), (0, 2, 0), 12, WHITE)  # corners under the light and blocks
    grid_quad("Ceiling", (-1, -1, 2), (0, 2, 0), (2, 0, 0), 4, WHITE)
    grid_quad("BackWall", (-1, 1, 0), (2, 0, 0), (0, 0, 2), 4, WHITE)
    grid_quad("RedWall", (-1, -1, 0), (0, 2, 0), (0, 0, 2), 4, RED)
    grid_quad("GreenWall", (1, -1, 0), (0, 0, 2), (0, 2, 0), 4, GREEN)
    for name, spec in (("ShortBlock", SHORT_BLOCK), ("TallBlock", TALL_BLOCK)):
        block(name, spec["centre"], spec["size"], spec["angle"], WHITE)
    light = bpy.data.lights.new("Light", "AREA")
    light.shape, light.size, light.energy = "SQUARE", LIGHT_SIZE, LIGHT_POWER
    light_object = bpy.data.objects.new("Light", light)
    light_object.location = (0.0, 0.0, LIGHT_HEIGHT)
    scene.collection.objects.link(light_object)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (0.0, -3.6, 1.0)
    camera.rotation_euler = (math.radians(90), 0.0, 0.0)
    camera.data.lens_unit, camera.data.angle = "FOV", math.radians(40)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene


def small_scene():
    """A floor with a block on it under a square area light: quick to bake."""
    scene = empty_scene()
    grid_quad("Floor", (-1, -1, 0), (2, 0, 0), (0, 2, 0), 4, WHITE)
    block("Block", (0.3, 0.2), (0.4, 0.4, 0.5), 10, RED)
    light = bpy.data.lights.new("Light", "AREA")
    light.shape, light.size, light.energy = "SQUARE", 0.5, 20.0
    light_object = bpy.data.objects.new("Light", light)
    light_object.location = (0.0, 0.0, 1.5)
    scene.collection.objects.link(light_object)
    settings = scene.penumbra
    settings.oracle, settings.eps, settings.resolution = "ceb", 0.05, 32
    return scene


def scene_state():
    """What a bake could change, as plain values: two equal states are the same scene to the user."""
    state = {}
    for obj in bpy.data.objects:
        entry = {"hidden": obj.hide_get(), "hide_render": obj.hide_render, "selected": obj.select_get(),
                 "slots": [(slot.link, slot.material.name if slot.material else None) for slot in obj.material_slots]}
        if obj.type == "MESH":
            mesh = obj.data
            uvs = {}
            for layer in mesh.uv_layers:
                values = np.empty(2 * len(layer.data))
                layer.data.foreach_get("uv", values)
                uvs[layer.name] = values.round(6).tolist()
            entry.update(mesh=mesh.name, uv_maps=uvs, active_uv=mesh.uv_layers.active_index,
                         attributes=sorted(attribute.name for attribute in mesh.attributes),
                         materials=[m.name if m else None for m in mesh.materials])
        state[obj.name] = entry
    state["active"] = bpy.context.view_layer.objects.active.name if bpy.context.view_layer.objects.active else None
    for kind in ("materials", "images", "meshes", "collections"):
        state[kind] = sorted(block.name for block in getattr(bpy.data, kind))
    return state


def image_pixels(image):
    pixels = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    return pixels.reshape(image.size[1], image.size[0], 4)


SCRATCH_DIRECTORIES = []


def scratch_directory():
    """A new folder, removed when the tests end."""
    SCRATCH_DIRECTORIES.append(tempfile.mkdtemp(prefix="penumbra_blender_test_"))
    return SCRATCH_DIRECTORIES[-1]


def run(*cases):
    """Runs the test cases; exits Blender with status 1 unless every test passed."""
    install_addon()
    suite = unittest.TestSuite(unittest.defaultTestLoader.loadTestsFromTestCase(case) for case in cases)
    outcome = unittest.TextTestRunner(stream=sys.stdout, verbosity=2).run(suite)
    for directory in SCRATCH_DIRECTORIES:
        shutil.rmtree(directory, ignore_errors=True)
    sys.exit(0 if outcome.wasSuccessful() and outcome.testsRun > 0 else 1)
