"""Lightmap sizes: Penumbra bakes every lightmap at one resolution R; an object that asked for a
smaller side s gets its UVs scaled by s / R, so its texels are exactly those of an s x s lightmap in
the image's bottom-left corner, which is then cropped out."""

import math

import numpy as np

from .scene_export import face_areas, fan_triangles, triangle_areas

MIN_SIDE, MAX_SIDE = 16, 16384  # Penumbra's bounds on a lightmap's side


def side_for_density(texels_per_unit, surface_area, uv_area):
    """The side that gives TEXELS_PER_UNIT over the surface (Penumbra's rule for OBJ UVs)."""
    if not (surface_area > 0 and uv_area > 0):
        return MIN_SIDE
    return clamp_side(math.ceil(texels_per_unit * math.sqrt(surface_area / uv_area)))


def clamp_side(side):
    return int(min(max(side, MIN_SIDE), MAX_SIDE))


def common_resolution(sides):
    return clamp_side(max(sides))


def uv_scale(side, resolution):
    return side / resolution


def crop(pixels, side):
    """The bottom-left SIDE x SIDE texels of PIXELS (height, width, channels), row 0 at the bottom."""
    return np.ascontiguousarray(pixels[:side, :side])


def surface_and_uv_area(surface):
    """The surface's area and that of its UVs (Surface of scene_export, with corner_uvs)."""
    triangles = fan_triangles(surface.face_sizes)
    return float(face_areas(surface).sum()), float(triangle_areas(surface.corner_uvs[triangles]).sum())
