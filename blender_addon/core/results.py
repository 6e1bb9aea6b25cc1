"""Reads what `penumbra bake` wrote: stats.json, mesh.gltf (adaptive meshes with vertex colours) and
<scene>_lightmapped.obj (each object's lightmap file and the UVs it was baked over)."""

import base64
import json
import os
from dataclasses import dataclass

import numpy as np

from .scene_export import to_blender_frame

GLTF_COMPONENTS = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}
GLTF_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


class ResultError(Exception):
    """Penumbra's outputs are missing or unreadable."""


def read_json(path):
    try:
        with open(path) as file:
            return json.load(file)
    except (OSError, ValueError) as error:
        raise ResultError(f"cannot read {path}: {error}")


def object_means(stats):
    """{object name in the OBJ: mean radiosity (r, g, b)} from stats.json."""
    return {entry["name"]: tuple(entry["mean_radiosity"]) for entry in stats.get("objects", [])}


@dataclass
class AdaptiveMesh:
    positions: np.ndarray  # (n, 3) Blender frame
    radiosity: np.ndarray  # (n, 3) linear
    triangles: np.ndarray  # (m, 3) counter-clockwise fronts


def gltf_accessor(document, buffers, index):
    accessor = document["accessors"][index]
    view = document["bufferViews"][accessor["bufferView"]]
    dtype = np.dtype(GLTF_COMPONENTS[accessor["componentType"]]).newbyteorder("<")
    width = GLTF_WIDTH[accessor["type"]]
    start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
    count = accessor["count"] * width
    values = np.frombuffer(buffers[view["buffer"]], dtype=dtype, count=count, offset=start)
    return values.reshape(-1, width) if width > 1 else values


def read_gltf_meshes(path, exposure):
    """{node name: AdaptiveMesh} from Penumbra's mesh.gltf, whose COLOR_0 is radiosity x exposure."""
    document = read_json(path)
    buffers = []
    for buffer in document.get("buffers", []):
        uri = buffer.get("uri", "")
        if not uri.startswith("data:"):
            raise ResultError(f"{path}: expected embedded buffers")
        buffers.append(base64.b64decode(uri.split(",", 1)[1]))
    meshes = {}
    for node in document.get("nodes", []):
        primitives = document["meshes"][node["mesh"]]["primitives"]
        attributes = primitives[0]["attributes"]
        positions = gltf_accessor(document, buffers, attributes["POSITION"]).astype(float)
        colours = gltf_accessor(document, buffers, attributes["COLOR_0"]).astype(float)[:, :3]
        triangles = np.concatenate([gltf_accessor(document, buffers, p["indices"]).reshape(-1, 3)
                                    for p in primitives]).astype(np.int64)
        meshes[node["name"]] = AdaptiveMesh(to_blender_frame(positions), colours / exposure, triangles)
    return meshes


@dataclass
class Lightmap:
    file: str          # absolute path of the EXR
    uvs: np.ndarray    # (k, 2) every UV the object's faces were baked over


def read_lightmaps(lightmapped_obj):
    """{object name: Lightmap} from the `o`, `# lightmap` and `vt` lines of <scene>_lightmapped.obj."""
    directory = os.path.dirname(lightmapped_obj)
    files, uvs, current = {}, {}, None
    try:
        with open(lightmapped_obj) as obj:
            for line in obj:
                if line.startswith("o "):
                    current = line[2:].strip()
                    uvs[current] = []
                elif line.startswith("# lightmap ") and current is not None:
                    files[current] = os.path.join(directory, line[len("# lightmap "):].strip())
                elif line.startswith("vt ") and current is not None:
                    uvs[current].append([float(value) for value in line.split()[1:3]])
    except OSError as error:
        raise ResultError(f"cannot read {lightmapped_obj}: {error.strerror}")
    return {name: Lightmap(file, np.array(uvs[name], dtype=float).reshape(-1, 2))
            for name, file in files.items()}


def baked_over(lightmap, exported_uvs):
    """True when Penumbra kept the exported UVs (it makes its own atlas when they overlap).

    The UVs go out exactly and Penumbra holds them in single precision, so the single-precision
    values compare exactly.
    """
    exported = {tuple(uv) for uv in np.asarray(exported_uvs, dtype=np.float32).tolist()}
    kept = lightmap.uvs.astype(np.float32).tolist()
    return len(kept) > 0 and all(tuple(uv) in exported for uv in kept)
