"""The scene Penumbra bakes, as plain data, and its OBJ/MTL form (README, "Scene conventions").

Blender is z up, OBJ y up: a Blender point (x, y, z) is the OBJ point (x, z, -y). That is a rotation,
so a face keeps its front (counter-clockwise) side. Coordinates are world space, Blender's units.
"""

import math
import re
from dataclasses import dataclass, field

import numpy as np

BLENDER_TO_OBJ = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

# Penumbra refuses Kd >= 1 (it would create energy); 0.99 keeps the solve converging quickly.
MAX_REFLECTANCE = 0.99

# Cycles' area light of power P over area A emits the exitance P / (4 A), measured against Cycles'
# own bake (tests/blender/area_light_units.py); Penumbra's Ke is exitance.
AREA_LIGHT_EXITANCE_PER_WATT_PER_AREA = 0.25

AREA_LIGHT_SHAPES = ("SQUARE", "RECTANGLE", "DISK", "ELLIPSE")
ROUND_LIGHT_SEGMENTS = 32


def to_obj_frame(points):
    return np.asarray(points, dtype=float) @ BLENDER_TO_OBJ.T


def to_blender_frame(points):
    return np.asarray(points, dtype=float) @ BLENDER_TO_OBJ


class ExportError(Exception):
    """A scene Penumbra cannot bake; the message names the object or material."""


@dataclass
class Material:
    name: str          # the user's name, for messages
    reflectance: tuple  # Kd, each channel in [0, MAX_REFLECTANCE]
    emission: tuple     # Ke, exitance

    def emits(self):
        return max(self.emission) > 0


@dataclass
class Surface:
    """One object's faces in world space (Blender frame)."""
    name: str                    # the user's object name
    positions: np.ndarray        # (V, 3)
    face_sizes: np.ndarray       # (F,) corners per face
    face_vertices: np.ndarray    # (sum of face_sizes,) vertex of each corner, faces one after another
    face_materials: np.ndarray   # (F,) index into ExportScene.materials
    corner_uvs: np.ndarray = None  # (sum of face_sizes, 2) lightmap UVs in [0, 1], or None


@dataclass
class ExportScene:
    materials: list = field(default_factory=list)
    surfaces: list = field(default_factory=list)
    warnings: list = field(default_factory=list)

    def add_material(self, material):
        self.materials.append(material)
        return len(self.materials) - 1

    def emits(self):
        """True when some face with area has an emitting material."""
        brightest = np.array([max(material.emission) for material in self.materials])
        return any((face_areas(surface) * brightest[surface.face_materials]).sum() > 0
                   for surface in self.surfaces)


def triangle_areas(points):
    """Areas of triangles (n, 3, 2 or 3) given by their corners."""
    a, b, c = points[:, 0], points[:, 1], points[:, 2]
    cross = np.cross(b - a, c - a)
    return 0.5 * (np.abs(cross) if cross.ndim == 1 else np.linalg.norm(cross, axis=1))


def fan_triangles(face_sizes):
    """Corner indices (n, 3) of a fan over each face, faces' corners stored one after another."""
    sizes = np.asarray(face_sizes, dtype=np.int64)
    counts = sizes - 2
    first_corner = np.repeat(np.cumsum(sizes) - sizes, counts)
    k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1
    return np.stack([first_corner, first_corner + k, first_corner + k + 1], axis=1)


def face_areas(surface):
    """The area of each face (a fan over its corners: faces are planar and convex, or triangles)."""
    triangles = fan_triangles(surface.face_sizes)
    corner_positions = surface.positions[surface.face_vertices]
    areas = triangle_areas(corner_positions[triangles])
    face_of_triangle = np.repeat(np.arange(len(surface.face_sizes)), np.asarray(surface.face_sizes) - 2)
    return np.bincount(face_of_triangle, weights=areas, minlength=len(surface.face_sizes))


def clamped_reflectance(colour, material_name, warnings):
    """Kd from a base colour, each channel in [0, MAX_REFLECTANCE]; warns when it had to clamp."""
    clamped = tuple(min(max(float(c), 0.0), MAX_REFLECTANCE) for c in colour[:3])
    if any(float(c) > MAX_REFLECTANCE for c in colour[:3]):
        warnings.append(f"material '{material_name}': base colour {format_colour(colour[:3])} is "
                        f"clamped to {format_colour(clamped)} (a reflectance of 1 creates energy)")
    return clamped


def format_colour(colour):
    return "(" + ", ".join(f"{c:.3g}" for c in colour) + ")"


def area_light_polygon(shape, size, size_y):
    """The light's outline in its own frame (z = 0), counter-clockwise seen from -z, where it emits.

    Round shapes become polygons of the ellipse's area, so that the emitted power is unchanged.
    """
    if shape not in AREA_LIGHT_SHAPES:
        raise ValueError(f"unknown area light shape {shape}")
    half_x = 0.5 * size
    half_y = 0.5 * (size if shape in ("SQUARE", "DISK") else size_y)
    if shape in ("SQUARE", "RECTANGLE"):
        return np.array([[-half_x, -half_y, 0], [-half_x, half_y, 0], [half_x, half_y, 0],
                         [half_x, -half_y, 0]], dtype=float)
    n = ROUND_LIGHT_SEGMENTS
    # An n-gon inscribed in radius r has area n r^2 sin(2 pi / n) / 2; scale it up to pi r^2.
    scale = math.sqrt(2 * math.pi / (n * math.sin(2 * math.pi / n)))
    angles = -2 * math.pi * np.arange(n) / n  # clockwise from +z is counter-clockwise from -z
    return np.stack([scale * half_x * np.cos(angles), scale * half_y * np.sin(angles), np.zeros(n)], axis=1)


def polygon_area_vector(corners):
    """Half the sum of the fan's cross products: the area times the unit normal."""
    origin = corners[0]
    return 0.5 * sum(np.cross(corners[i] - origin, corners[i + 1] - origin)
                     for i in range(1, len(corners) - 1))


def add_area_light(scene, name, shape, size, size_y, matrix_world, colour, power):
    """Adds an area light as a black one-sided emitter whose exitance matches Cycles' light."""
    matrix = np.asarray(matrix_world, dtype=float)
    local = area_light_polygon(shape, size, size_y)
    corners = local @ matrix[:3, :3].T + matrix[:3, 3]
    area_vector = polygon_area_vector(corners)
    area = float(np.linalg.norm(area_vector))
    if not area > 0:
        scene.warnings.append(f"area light '{name}' has no area and is left out")
        return
    emits_along = matrix[:3, :3] @ np.array([0.0, 0.0, -1.0])
    if np.dot(area_vector, emits_along) < 0:  # a mirroring matrix turned the outline over
        corners = corners[::-1]
    exitance = tuple(AREA_LIGHT_EXITANCE_PER_WATT_PER_AREA * power * c / area for c in colour[:3])
    material = scene.add_material(Material(f"light {name}", (0.0, 0.0, 0.0), exitance))
    count = len(corners)
    if count == 4:
        sizes, vertices = np.array([4]), np.arange(4)
    else:  # a fan from the centre keeps the round outline's triangles well shaped
        corners = np.vstack([corners, corners.mean(axis=0)])
        sizes = np.full(count, 3)
        vertices = np.stack([np.full(count, count), np.arange(count), (np.arange(count) + 1) % count],
                            axis=1).ravel()
    scene.surfaces.append(Surface(name, corners, sizes, vertices, np.full(len(sizes), material)))


def safe_names(names):
    """OBJ-safe, unique names (Penumbra's OBJ reader splits at blanks): blanks become '_'."""
    used, result = set(), []
    for name in names:
        base = re.sub(r"[\s#]", "_", name) or "unnamed"
        candidate, n = base, 2
        while candidate.lower() in used:
            candidate, n = f"{base}_{n}", n + 1
        used.add(candidate.lower())
        result.append(candidate)
    return result


@dataclass
class WrittenScene:
    """What the OBJ file calls things, to read Penumbra's outputs and messages back."""
    object_names: list    # per surface, its name in the OBJ (and in Penumbra's outputs)
    material_names: list  # per material, its name in the MTL
    object_lines: list    # per surface, (first, last) OBJ line holding its data

    def explain(self, message, scene):
        """Penumbra's message with OBJ names and lines turned back into the user's names."""
        def object_at_line(match):
            line = int(match.group(1))
            for index, (first, last) in enumerate(self.object_lines):
                if first <= line <= last:
                    return f"object '{scene.surfaces[index].name}':"
            return match.group(0)
        message = re.sub(r"\S+\.obj:(\d+):", object_at_line, message)
        for written, surface in zip(self.object_names, scene.surfaces):
            message = message.replace(f"'{written}'", f"'{surface.name}'")
        for written, material in zip(self.material_names, scene.materials):
            message = message.replace(f"'{written}'", f"'{material.name}'")
        return message


def write_scene(scene, obj_path):
    """Writes OBJ_PATH and its MTL beside it; returns the WrittenScene."""
    mtl_path = re.sub(r"\.obj$", "", obj_path) + ".mtl"
    material_names = safe_names([material.name for material in scene.materials])
    with open(mtl_path, "w") as mtl:
        for name, material in zip(material_names, scene.materials):
            mtl.write(f"newmtl {name}\nKd {' '.join(f'{c:.9g}' for c in material.reflectance)}\n"
                      f"Ke {' '.join(f'{c:.9g}' for c in material.emission)}\n\n")
    object_names = safe_names([surface.name for surface in scene.surfaces])
    object_lines = []
    with open(obj_path, "w") as obj:
        obj.write(f"mtllib {mtl_path.rsplit('/', 1)[-1]}\n")
        line, vertex_base, uv_base = 2, 1, 1
        for name, surface in zip(object_names, scene.surfaces):
            chunk = surface_text(name, surface, material_names, vertex_base, uv_base)
            obj.write(chunk)
            lines = chunk.count("\n")
            object_lines.append((line, line + lines - 1))
            line += lines
            vertex_base += len(surface.positions)
            uv_base += 0 if surface.corner_uvs is None else len(surface.corner_uvs)
    return WrittenScene(object_names, material_names, object_lines)


def surface_text(name, surface, material_names, vertex_base, uv_base):
    positions = to_obj_frame(surface.positions)
    parts = [f"o {name}\n", "".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in positions)]
    if surface.corner_uvs is not None:
        # Exact, so that results.baked_over can recognise them in Penumbra's lightmapped OBJ.
        parts.append("".join(f"vt {u!r} {v!r}\n" for u, v in surface.corner_uvs.astype(float).tolist()))
    starts = np.concatenate([[0], np.cumsum(surface.face_sizes)[:-1]])
    order = np.argsort(surface.face_materials, kind="stable")  # one usemtl per material
    current = None
    for face in order:
        material = surface.face_materials[face]
        if material != current:
            parts.append(f"usemtl {material_names[material]}\n")
            current = material
        corners = range(starts[face], starts[face] + surface.face_sizes[face])
        if surface.corner_uvs is None:
            parts.append("f " + " ".join(str(vertex_base + surface.face_vertices[c]) for c in corners) + "\n")
        else:
            parts.append("f " + " ".join(f"{vertex_base + surface.face_vertices[c]}/{uv_base + c}"
                                         for c in corners) + "\n")
    return "".join(parts)
