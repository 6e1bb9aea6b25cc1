"""The Cycles peer of `penumbra study`: bakes the radiosity of the receiver on the study's grid.

Run with Blender's bundled Python:
    blender -b --factory-startup -noaudio --python study/cycles_bake.py -- \
        --scene S.obj --grid GRID.json --samples N [--samples N2 ...] --out-dir DIR [--threads 2]

GRID.json, in OBJ coordinates: {"receiver": name, "n": n, "origin": [x,y,z], "u_axis": [x,y,z],
"v_axis": [x,y,z], "normal": [x,y,z]}; cell (i, j) spans origin + [i, i+1]/n·u_axis + [j, j+1]/n·v_axis.

For each sample count the scene is rebuilt from scratch and baked, and two files are written:
  DIR/cycles_<N>.csv   header i,j,r,g,b; one row per cell, j-major (j outer, i inner): the reflected
                       radiosity baked into texel (i, j), which covers exactly cell (i, j). Measured
                       against exact form factors it is the value at the cell's centre within ~2%,
                       except in texels a triangle edge of the receiver cuts: Cycles 3.4 mirrors
                       jittered samples back into their triangle, off by up to ~14% where the
                       radiosity changes steeply across the texel.
  DIR/cycles_<N>.json  {"samples", "bake_seconds" (bpy.ops.object.bake alone), "process_seconds"
                       (Blender's start-up, plus this count's scene build, bake and output: what a run
                       with this count alone takes), "startup_seconds", "setup_seconds", "blender"}.

The OBJ is read here, not by Blender's importer, so that objects are Penumbra's: named by `o`, or by
`g` when the file has no `o` (Blender 3.4's importer does not split objects at `g`), with coordinates
kept as they are (y up). Materials are Penumbra's: Diffuse BSDF of colour Kd; an emitter adds an
Emission of strength 1 and colour Ke from its front face only, as Penumbra's emitters are one-sided.
Any failure prints one line and exits with status 1.
"""

import argparse
import json
import os
import sys
import time

import bpy
import mathutils

DEFAULT_REFLECTANCE = (0.5, 0.5, 0.5)  # Penumbra's material for faces without one
BAKE_UV_LAYER = "penumbra_grid"
# Receiver faces farther than this fraction of the grid's diagonal from the grid's plane are not baked.
PLANE_TOLERANCE = 1e-5


class BakeError(Exception):
    pass


def parse_arguments(argv):
    parser = argparse.ArgumentParser(prog="cycles_bake.py", description=__doc__.split("\n")[0])
    parser.add_argument("--scene", required=True, help="OBJ file (with its MTL libraries)")
    parser.add_argument("--grid", required=True, help="grid JSON written by penumbra study")
    parser.add_argument("--samples", type=int, action="append", required=True,
                        help="Cycles samples per texel; repeat for several bakes")
    parser.add_argument("--out-dir", required=True, help="directory for cycles_<N>.csv/.json")
    parser.add_argument("--threads", type=int, default=2, help="CPU threads for Cycles")
    arguments = parser.parse_args(argv)
    if any(samples < 1 for samples in arguments.samples):
        parser.error("--samples must be at least 1")
    if arguments.threads < 1:
        parser.error("--threads must be at least 1")
    return arguments


def seconds_since_process_start():
    """Wall time since this process (Blender) started, from the kernel's process start time."""
    with open("/proc/self/stat") as stat:
        # The command name (field 2) may hold spaces; the fields after its closing parenthesis do not.
        fields_after_name = stat.read().rsplit(")", 1)[1].split()
    start_ticks = int(fields_after_name[19])  # field 22, starttime, in clock ticks after boot
    with open("/proc/uptime") as uptime:
        seconds_since_boot = float(uptime.read().split()[0])
    return seconds_since_boot - start_ticks / os.sysconf("SC_CLK_TCK")


def read_grid(path):
    try:
        with open(path) as grid_file:
            grid = json.load(grid_file)
        receiver, n = str(grid["receiver"]), int(grid["n"])
        origin, u_axis, v_axis, normal = (mathutils.Vector([float(c) for c in grid[key]])
                                          for key in ("origin", "u_axis", "v_axis", "normal"))
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise BakeError(f"{path}: not a grid file ({error})")
    if n < 1 or u_axis.length_squared == 0 or v_axis.length_squared == 0 or normal.length == 0:
        raise BakeError(f"{path}: n must be >= 1 and the axes and normal non-zero")
    return {"receiver": receiver, "n": n, "origin": origin, "u_axis": u_axis, "v_axis": v_axis,
            "normal": normal.normalized()}


def parse_colour(tokens, path, line_number):
    try:
        values = [float(token) for token in tokens]
    except ValueError:
        values = []
    if len(values) == 1:
        values *= 3
    if len(values) != 3:
        raise BakeError(f"{path}:{line_number}: expected one or three numbers")
    return tuple(values)


def read_mtl(path, materials):
    """Adds {name: {"kd": rgb, "ke": rgb}} for every newmtl of the MTL file to materials."""
    current = None
    with open(path, errors="replace") as mtl:
        for line_number, line in enumerate(mtl, 1):
            tokens = line.split()
            if not tokens:
                continue
            if tokens[0] == "newmtl":
                current = line.strip()[len("newmtl"):].strip()
                materials[current] = {"kd": DEFAULT_REFLECTANCE, "ke": (0.0, 0.0, 0.0)}
            elif tokens[0] in ("Kd", "Ke") and current is not None:
                materials[current][tokens[0].lower()] = parse_colour(tokens[1:], path, line_number)


def read_obj(path):
    """Reads positions and faces grouped by object and material, the way Penumbra's loader does."""
    try:
        with open(path, errors="replace") as obj:
            lines = obj.readlines()
    except OSError as error:
        raise BakeError(f"{path}: cannot read the scene ({error.strerror})")
    has_o = any(line.startswith("o ") for line in lines)
    positions, materials = [], {}
    objects = {}  # name -> {"faces": [[position index]], "materials": [material name or None]}
    object_name, material_name = "default", None
    for line_number, line in enumerate(lines, 1):
        tokens = line.split()
        if not tokens:
            continue
        keyword, rest = tokens[0], line.strip()[len(tokens[0]):].strip()
        if keyword == "v":
            try:
                positions.append(tuple(float(c) for c in tokens[1:4]))
            except ValueError:
                raise BakeError(f"{path}:{line_number}: bad vertex")
        elif keyword == "o" or (keyword == "g" and not has_o):
            object_name = rest or "default"
        elif keyword == "usemtl":
            material_name = rest
        elif keyword == "mtllib":
            for library in rest.split():
                library_path = os.path.join(os.path.dirname(path), library)
                if os.path.exists(library_path):
                    read_mtl(library_path, materials)
                else:
                    print(f"warning: {library_path} not found; its materials are grey",
                          file=sys.stderr)
        elif keyword == "f":
            try:
                indices = [int(token.split("/")[0]) for token in tokens[1:]]
            except ValueError:
                raise BakeError(f"{path}:{line_number}: bad face")
            face = [index - 1 if index > 0 else len(positions) + index for index in indices]
            if len(face) < 3 or any(not 0 <= index < len(positions) for index in face):
                raise BakeError(f"{path}:{line_number}: face index out of range")
            entry = objects.setdefault(object_name, {"faces": [], "materials": []})
            entry["faces"].append(face)
            entry["materials"].append(material_name)
    return positions, objects, materials


def make_material(name, colours):
    """Diffuse of colour Kd; emitters add Emission(Ke, strength 1) on the front face only."""
    kd, ke = colours["kd"], colours["ke"]
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    output = nodes.new("ShaderNodeOutputMaterial")
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*kd, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0
    if max(ke) > 0:
        emission = nodes.new("ShaderNodeEmission")
        emission.inputs["Color"].default_value = (*ke, 1.0)
        emission.inputs["Strength"].default_value = 1.0
        geometry = nodes.new("ShaderNodeNewGeometry")
        front_only = nodes.new("ShaderNodeMixShader")  # factor 1 (back face) picks the empty input
        links.new(geometry.outputs["Backfacing"], front_only.inputs["Fac"])
        links.new(emission.outputs["Emission"], front_only.inputs[1])
        surface = nodes.new("ShaderNodeAddShader")
        links.new(diffuse.outputs["BSDF"], surface.inputs[0])
        links.new(front_only.outputs["Shader"], surface.inputs[1])
        links.new(surface.outputs["Shader"], output.inputs["Surface"])
    else:
        links.new(diffuse.outputs["BSDF"], output.inputs["Surface"])
    return material


def build_scene(positions, objects, material_colours):
    """Creates one mesh object per OBJ object, in OBJ coordinates; returns {name: object}."""
    blender_materials = {}
    created = {}
    for object_name, entry in objects.items():
        used = sorted(set(entry["materials"]), key=lambda name: (name is not None, name or ""))
        slot_of = {name: slot for slot, name in enumerate(used)}
        vertex_of = {}
        faces = [[vertex_of.setdefault(index, len(vertex_of)) for index in face]
                 for face in entry["faces"]]
        vertices = [None] * len(vertex_of)
        for index, vertex in vertex_of.items():
            vertices[vertex] = positions[index]
        mesh = bpy.data.meshes.new(object_name)
        mesh.from_pydata(vertices, [], faces)
        for name in used:
            if name not in blender_materials:
                colours = material_colours.get(name)
                if colours is None:
                    if name is not None:
                        print(f"warning: material '{name}' is not defined; it is grey",
                              file=sys.stderr)
                    colours = {"kd": DEFAULT_REFLECTANCE, "ke": (0.0, 0.0, 0.0)}
                blender_materials[name] = (make_material(name or "default", colours), colours)
            mesh.materials.append(blender_materials[name][0])
        mesh.polygons.foreach_set("material_index", [slot_of[name] for name in entry["materials"]])
        mesh.update()
        blender_object = bpy.data.objects.new(object_name, mesh)
        bpy.context.scene.collection.objects.link(blender_object)
        blender_object["penumbra_emits"] = any(
            max(blender_materials[name][1]["ke"]) > 0 for name in used)
        created[object_name] = blender_object
    return created


def configure_cycles(scene, samples, threads):
    scene.render.engine = "CYCLES"
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = samples
    cycles.use_adaptive_sampling = False  # it stops the error from falling with more samples
    cycles.use_denoising = False
    cycles.seed = 0
    cycles.max_bounces = 32
    cycles.diffuse_bounces = 32
    cycles.sample_clamp_direct = 0.0
    cycles.sample_clamp_indirect = 0.0
    cycles.light_sampling_threshold = 0.0  # keep every light sample: no probabilistic cut-off
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    background.inputs["Strength"].default_value = 0.0
    scene.world = world
    bake = scene.render.bake
    bake.margin = 0
    bake.use_pass_direct = bake.use_pass_indirect = bake.use_pass_color = True


def map_receiver_to_grid(receiver, grid):
    """UVs so that the grid's rectangle is [0,1]²; faces off the grid's plane get a point UV."""
    mesh = receiver.data
    origin, u_axis, v_axis, normal = grid["origin"], grid["u_axis"], grid["v_axis"], grid["normal"]
    tolerance = PLANE_TOLERANCE * (u_axis + v_axis).length
    uv_layer = mesh.uv_layers.new(name=BAKE_UV_LAYER)
    faces_on_grid = 0
    for polygon in mesh.polygons:
        corners = [mesh.vertices[mesh.loops[loop].vertex_index].co for loop in polygon.loop_indices]
        on_grid = (polygon.normal.dot(normal) > 0 and
                   all(abs((corner - origin).dot(normal)) <= tolerance for corner in corners))
        faces_on_grid += on_grid
        for loop, corner in zip(polygon.loop_indices, corners):
            offset = corner - origin
            # A degenerate UV triangle outside [0,1]² covers no texel, so the face is not baked.
            uv_layer.data[loop].uv = ((offset.dot(u_axis) / u_axis.length_squared,
                                       offset.dot(v_axis) / v_axis.length_squared)
                                      if on_grid else (-1.0, -1.0))
    if faces_on_grid == 0:
        raise BakeError(f"receiver '{receiver.name}' has no face in the grid's plane facing "
                        f"along the grid's normal")


def add_bake_target(receiver, n):
    image = bpy.data.images.new(BAKE_UV_LAYER, width=n, height=n, alpha=False, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"
    for material in receiver.data.materials:
        texture = material.node_tree.nodes.new("ShaderNodeTexImage")
        texture.image = image
        material.node_tree.nodes.active = texture  # the bake writes into the active image node
    return image


def bake_once(obj_path, grid, samples, threads):
    """Builds the scene, bakes the receiver; returns (rgb per cell [j][i], bake seconds)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    positions, objects, material_colours = read_obj(obj_path)
    created = build_scene(positions, objects, material_colours)
    receiver = created.get(grid["receiver"])
    if receiver is None:
        raise BakeError(f"{obj_path}: no object '{grid['receiver']}' (objects: "
                        f"{', '.join(sorted(created)) or 'none'})")
    if receiver["penumbra_emits"]:
        raise BakeError(f"receiver '{grid['receiver']}' emits; the DIFFUSE bake measures only "
                        f"reflected light")
    scene = bpy.context.scene
    configure_cycles(scene, samples, threads)
    map_receiver_to_grid(receiver, grid)
    image = add_bake_target(receiver, grid["n"])
    for blender_object in scene.objects:
        blender_object.select_set(blender_object == receiver)
    bpy.context.view_layer.objects.active = receiver
    start = time.perf_counter()
    try:
        bpy.ops.object.bake(type="DIFFUSE", pass_filter={"DIRECT", "INDIRECT", "COLOR"}, margin=0,
                            use_clear=True, target="IMAGE_TEXTURES", uv_layer=BAKE_UV_LAYER)
    except RuntimeError as error:
        raise BakeError(f"Cycles bake failed: {str(error).strip()}")
    bake_seconds = time.perf_counter() - start
    n = grid["n"]
    pixels = [0.0] * (4 * n * n)
    image.pixels.foreach_get(pixels)  # linear floats, RGBA, rows from the bottom (v = 0)
    cells = [[pixels[4 * (j * n + i):4 * (j * n + i) + 3] for i in range(n)] for j in range(n)]
    return cells, bake_seconds


def write_outputs(out_dir, samples, cells, timings):
    stem = os.path.join(out_dir, f"cycles_{samples}")
    with open(stem + ".csv", "w") as csv:
        csv.write("i,j,r,g,b\n")
        for j, row in enumerate(cells):
            for i, (r, g, b) in enumerate(row):
                csv.write(f"{i},{j},{r:.9g},{g:.9g},{b:.9g}\n")
    with open(stem + ".json", "w") as info:
        json.dump({"samples": samples, **timings, "blender": bpy.app.version_string}, info,
                  indent=2)
        info.write("\n")


def main(argv):
    startup_seconds = seconds_since_process_start()
    arguments = parse_arguments(argv)
    grid = read_grid(arguments.grid)
    os.makedirs(arguments.out_dir, exist_ok=True)
    for samples in arguments.samples:
        start = time.perf_counter()
        cells, bake_seconds = bake_once(arguments.scene, grid, samples, arguments.threads)
        elapsed = time.perf_counter() - start  # writing the small outputs adds milliseconds
        write_outputs(arguments.out_dir, samples, cells, {
            "bake_seconds": bake_seconds, "process_seconds": startup_seconds + elapsed,
            "startup_seconds": startup_seconds, "setup_seconds": elapsed - bake_seconds})


if __name__ == "__main__":
    arguments_after_separator = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        main(arguments_after_separator)
    except (BakeError, OSError) as error:
        print(f"cycles_bake: {error}", file=sys.stderr)
        sys.exit(1)
    except Exception as error:  # Blender exits 0 after an uncaught exception in a script
        print(f"cycles_bake: unexpected {type(error).__name__}: {error}", file=sys.stderr)
        sys.exit(1)
