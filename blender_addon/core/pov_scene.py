"""scene.pov for a bake's scene.inc, seen from a Blender camera (the conventions of Penumbra's own
scene.pov: POV-Ray is left-handed with y up, so an OBJ point (x, y, z) is <x, y, -z>)."""

import math
import os
import shutil

import numpy as np

from .scene_export import to_obj_frame


class PovError(Exception):
    """No bake to export, or POV-Ray failed."""


def pov_vector(v):
    return "<" + ",".join(f"{c + 0.0:.9g}" for c in v) + ">"


def to_pov(point_obj):
    return np.array([point_obj[0], point_obj[1], -point_obj[2]])


def camera_block(position, direction, up, vertical_fov_degrees, aspect):
    """POSITION, DIRECTION, UP in Blender's frame; DIRECTION's length 1/(2 tan(fov/2)) over an up of
    length 1 gives the vertical field of view, and look_at turns the three together."""
    position, direction, up = (to_pov(to_obj_frame(np.asarray(v, dtype=float)))
                               for v in (position, direction, up))
    focal = 0.5 / math.tan(0.5 * math.radians(vertical_fov_degrees))
    target = position + direction / np.linalg.norm(direction)
    return (f"camera {{\n  perspective\n  location {pov_vector(position)}\n  direction <0,0,{focal:.9g}>\n"
            f"  up <0,1,0>\n  right <{aspect:.9g},0,0>\n  sky {pov_vector(up / np.linalg.norm(up))}\n"
            f"  look_at {pov_vector(target)}\n}}\n")


def render_command(povray, width, height):
    return [povray, "+Iscene.pov", "+Oscene.png", f"+W{width}", f"+H{height}", "+A0.1", "-D", "-V"]


def write_pov_scene(bake_directory, destination, camera, width, height, aspect):
    """Copies the bake's scene.inc and lightmaps to DESTINATION and writes scene.pov there.

    CAMERA: (position, direction, up, vertical field of view in degrees), Blender's frame; ASPECT:
    the picture's width over its height (pixels need not be square).
    """
    include = os.path.join(bake_directory, "scene.inc")
    if not os.path.isfile(include):
        raise PovError("No baked scene to export: bake first")
    os.makedirs(destination, exist_ok=True)
    shutil.copyfile(include, os.path.join(destination, "scene.inc"))
    lightmaps = os.path.join(bake_directory, "lightmaps")
    if os.path.isdir(lightmaps):
        shutil.copytree(lightmaps, os.path.join(destination, "lightmaps"), dirs_exist_ok=True)
    position, direction, up, fov = camera
    pov = ("// Penumbra bake seen from the Blender camera; every surface emits its baked light.\n"
           f"// Render from this directory: {' '.join(render_command('povray', width, height))}\n"
           "#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\nbackground { rgb 0 }\n"
           + camera_block(position, direction, up, fov, aspect)
           + '#include "scene.inc"\n')
    path = os.path.join(destination, "scene.pov")
    with open(path, "w") as file:
        file.write(pov)
    return path
