"""The outputs of real bakes of M3 and the Cornell box read by the programs they are made for.

POV-Ray renders scene.pov into linear EXR, and each pixel is checked against the probed radiosity of
the surface point its ray hits, found by our own pinhole camera and ray cast; lightmap texels are
checked against probes at the points their UVs map to; the PLY mesh is checked for cracks against the
input faces; Blender imports the glTF, the PLY and a lightmap.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import OpenImageIO as oiio

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bake_geometry as geo  # noqa: E402

RENDER_SIZE = 96
EPS = "0.02"
EXPOSURE = 100.0  # M3's floor radiosity is about 0.01: this brings its displayed value near 0.3
M3_LIGHTMAP_RES = "256"
CORNELL_LIGHTMAP_RES = "128"
# M3 seen from beside and above the floor, below the light (so that its emitting face shows) and
# under the occluder's edge, onto the umbra beneath it.
M3_CAMERA = {"position": [-0.75, 1.5, 3.2], "look_direction": [1.0, -1.0, -3.2], "up": [0.0, 1.0, 0.0],
             "vertical_fov_degrees": 60.0}
WORK = None


def setUpModule():
    global WORK
    for program in ("povray", "blender"):
        if shutil.which(program) is None:
            raise AssertionError(f"{program} is not on PATH: the outputs cannot be checked in it")
    WORK = tempfile.mkdtemp(prefix="penumbra_outputs_")


def tearDownModule():
    shutil.rmtree(WORK, ignore_errors=True)


def read_image(path):
    """Float pixels (rows top to bottom, columns, channels) of an image, as OpenImageIO reads it."""
    image = oiio.ImageInput.open(path)
    if image is None:
        raise AssertionError(f"OpenImageIO cannot open {path}: {oiio.geterror()}")
    pixels = image.read_image(format="float")
    image.close()
    return np.asarray(pixels, dtype=np.float64)[..., :3]


def render(out_dir):
    """scene.pov rendered by POV-Ray into linear EXR, one ray per pixel."""
    result = subprocess.run(["povray", "+Iscene.pov", "+Orender.exr", "+FE", f"+W{RENDER_SIZE}", f"+H{RENDER_SIZE}",
                             "-A", "Display=off"], cwd=out_dir, capture_output=True, text=True, timeout=300)
    if result.returncode != 0 or not os.path.exists(os.path.join(out_dir, "render.exr")):
        raise AssertionError(f"povray failed in {out_dir} ({result.returncode}): {result.stderr[-2000:]}")
    return read_image(os.path.join(out_dir, "render.exr"))


def plane_axes(normal):
    """Two unit vectors spanning the plane of a unit normal."""
    helper = np.array([1.0, 0, 0]) if abs(normal[0]) < 0.9 else np.array([0, 0, 1.0])
    first = np.cross(normal, helper)
    first /= np.linalg.norm(first)
    return first, np.cross(normal, first)


def inside_polygon(polygon, point, margin):
    """True when a point lies inside a convex polygon (2D or planar 3D) at least `margin` from its outline."""
    polygon = np.asarray(polygon, dtype=float)
    if polygon.shape[1] == 3:
        normal = np.cross(polygon[1] - polygon[0], polygon[2] - polygon[0])
        normal /= np.linalg.norm(normal)
        a, b = plane_axes(normal)
        polygon = np.stack([polygon @ a, polygon @ b], axis=1)
        point = np.array([point @ a, point @ b])
    area = sum(np.cross(polygon[i], polygon[(i + 1) % len(polygon)]) for i in range(len(polygon)))
    sign = 1.0 if area > 0 else -1.0
    for i in range(len(polygon)):
        edge = polygon[(i + 1) % len(polygon)] - polygon[i]
        distance = sign * np.cross(edge, point - polygon[i]) / np.linalg.norm(edge)
        if distance < margin:
            return False
    return True


def light_visibility(scene, points, samples=8):
    """Fraction of a grid of points on the light that each point sees past every other face (a
    number for one point, an array for an (N, 3) array of them)."""
    light = next(face.corners for face in scene.faces if face.object == "light")
    u = (np.arange(samples) + 0.5) / samples
    s, t = np.meshgrid(u, u)
    s, t = s.reshape(-1, 1), t.reshape(-1, 1)
    targets = (1 - s) * (1 - t) * light[0] + s * (1 - t) * light[1] + s * t * light[2] + (1 - s) * t * light[3]
    origins = np.atleast_2d(points)
    starts = np.repeat(origins, len(targets), axis=0)
    distance, face, _ = geo.cast_rays(scene, starts, np.tile(targets, (len(origins), 1)) - starts)
    blocked = (distance < 1 - 1e-6) & np.array([f >= 0 and scene.faces[f].object != "light" for f in face])
    visible = 1 - blocked.reshape(len(origins), len(targets)).mean(axis=1)
    return visible if np.ndim(points) == 2 else visible[0]


def floor_grid(scene, step):
    """Points of the floor face on a square grid, away from its outline."""
    floor = next(face for face in scene.faces if face.object == "floor")
    low, high = floor.corners.min(axis=0), floor.corners.max(axis=0)
    for x in np.arange(low[0] + step, high[0], step):
        for z in np.arange(low[2] + step, high[2], step):
            point = np.array([x, low[1], z])
            if inside_polygon(floor.corners, point, step / 2):
                yield point


class PixelSurvey:
    """The pixels of a render as our camera sees the scene: for each pixel centre, the face its ray
    hits first, the point, and probes there and around it (two texels away along the surface, to
    tell smooth places from steep ones)."""

    def __init__(self, scene, camera, receivers, offset, margin):
        self.scene = scene
        self.camera = geo.PinholeCamera(camera, RENDER_SIZE, RENDER_SIZE)
        rays = self.camera.pixel_rays().reshape(-1, 3)
        _, self.face, self.point = geo.cast_rays(scene, self.camera.position, rays)
        names = np.array([scene.faces[f].object if f >= 0 else "" for f in self.face])
        self.object = names.reshape(RENDER_SIZE, RENDER_SIZE)
        # Pixels whose 3x3 block sees only one receiver face: away from every silhouette.
        face_image = self.face.reshape(RENDER_SIZE, RENDER_SIZE)
        uniform = np.zeros_like(face_image, dtype=bool)
        uniform[1:-1, 1:-1] = True
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                shifted = face_image[1 + dr:RENDER_SIZE - 1 + dr, 1 + dc:RENDER_SIZE - 1 + dc]
                uniform[1:-1, 1:-1] &= shifted == face_image[1:-1, 1:-1]
        self.uniform = uniform
        self.pixels, points, normals = [], [], []
        for index in np.flatnonzero(uniform.reshape(-1)):
            face = self.face[index]
            if face < 0 or scene.faces[face].object not in receivers:
                continue
            normal = scene.faces[face].normal
            if not inside_polygon(scene.faces[face].corners, self.point[index], margin):
                continue
            a, b = plane_axes(normal)
            self.pixels.append(divmod(index, RENDER_SIZE))
            for step in (np.zeros(3), offset * a, -offset * a, offset * b, -offset * b):
                points.append(self.point[index] + step)
                normals.append(normal)
        self.probe_points, self.probe_normals = np.array(points), np.array(normals)

    def pixel_seeing(self, point, name):
        """(row, column) of the pixel whose centre's ray hits `name` within its own footprint of the
        point, away from silhouettes; None when there is none."""
        col, row = self.camera.project(point)
        r, c = int(row), int(col)
        if not (0 < r < RENDER_SIZE - 1 and 0 < c < RENDER_SIZE - 1) or not self.uniform[r, c]:
            return None
        if self.object[r, c] != name:
            return None
        hit = self.point.reshape(RENDER_SIZE, RENDER_SIZE, 3)
        footprint = max(np.linalg.norm(hit[r + dr, c + dc] - hit[r, c])
                        for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)))
        return (r, c) if np.linalg.norm(hit[r, c] - point) <= footprint else None

    def write_probes(self, path):
        geo.write_probe_points(path, self.probe_points, self.probe_normals)

    def smooth_pixels(self, radiosity):
        """(rows, columns, probed radiosity, index of each among the pixels) of the pixels where the
        reconstruction is smooth: the four probes around each agree with the centre within 2% and
        their mean with it within 0.3%."""
        groups = radiosity.reshape(-1, 5, 3)
        centre, around = groups[:, 0], groups[:, 1:]
        scale = np.maximum(centre, 1e-300)
        spread = np.max(np.abs(around - centre[:, None]) / scale[:, None], axis=(1, 2))
        curvature = np.max(np.abs(around.mean(axis=1) - centre) / scale, axis=1)
        keep = (spread <= 0.02) & (curvature <= 0.003) & np.all(centre > 0, axis=1)
        rows = np.array([p[0] for p in self.pixels])[keep]
        cols = np.array([p[1] for p in self.pixels])[keep]
        return rows, cols, centre[keep], np.flatnonzero(keep)

    def shown(self, mode, out_dir, radiosity, chosen):
        """What a render of `mode` should show at the chosen pixels' centres, before exposure: the probed
        radiosity for lightmaps (texels are gathered like probes), the linear interpolation of mesh.ply's
        vertex colours for vertex colours (gathered at the vertices only, so not the probe inside a
        large triangle)."""
        if mode != "vertex colours":
            return radiosity
        return vertex_colours_at(os.path.join(out_dir, "mesh.ply"), self.probe_points[0::5][chosen],
                                 self.probe_normals[0::5][chosen])


def vertex_colours_at(ply, points, normals):
    """Barycentric interpolation of the PLY's vertex radiosity at each point, over the triangle facing
    the point's normal whose plane holds it and that contains it."""
    vertices, triangles = geo.read_binary_ply(ply)
    positions = np.stack([vertices[c] for c in "xyz"], axis=1).astype(np.float64)
    radiosity = np.stack([vertices[f"radiosity_{c}"] for c in "rgb"], axis=1).astype(np.float64)
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    size = np.ptp(positions, axis=0).max()
    values = []
    for point, facing in zip(points, normals):
        near = np.flatnonzero((normal @ facing > 0.99) & (np.abs(np.einsum("ij,ij->i", point - a, normal)) < 1e-5 * size))
        e1, e2, d = b[near] - a[near], c[near] - a[near], point - a[near]
        d11, d12, d22 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
        d1, d2 = (d * e1).sum(1), (d * e2).sum(1)
        denominator = d11 * d22 - d12 * d12
        v = (d22 * d1 - d12 * d2) / denominator
        w = (d11 * d2 - d12 * d1) / denominator
        u = 1 - v - w
        inside = np.min([u, v, w], axis=0)
        best = int(np.argmax(inside))
        if inside[best] < -1e-6:
            raise AssertionError(f"no triangle of {ply} holds {point.tolist()}")
        t = triangles[near[best]]
        values.append(u[best] * radiosity[t[0]] + v[best] * radiosity[t[1]] + w[best] * radiosity[t[2]])
    return np.array(values)


def texel_size(scene, lightmap_res):
    """About the side of a lightmap texel in scene units on the largest face: its extent over the
    resolution less the two gutters of 3 texels."""
    return max(np.ptp(face.corners, axis=0).max() for face in scene.faces) / (int(lightmap_res) - 6)


class PovRayOnM3(unittest.TestCase):
    """Vertex-colour and lightmap modes of scene.pov rendered from a camera of our own."""

    @classmethod
    def setUpClass(cls):
        cls.scene = geo.ObjScene(geo.example("m3"))
        cls.dir = os.path.join(WORK, "m3_pov")
        os.makedirs(cls.dir)
        camera_file = os.path.join(cls.dir, "camera.json")
        with open(camera_file, "w") as f:
            json.dump(M3_CAMERA, f)
        offset = 2 * texel_size(cls.scene, M3_LIGHTMAP_RES)
        cls.survey = PixelSurvey(cls.scene, M3_CAMERA, {"floor"}, offset, 2 * offset)
        probe_file = os.path.join(cls.dir, "pixels.csv")
        cls.survey.write_probes(probe_file)
        common = ["--eps", EPS, "--pov", "--camera", camera_file, "--exposure", str(EXPOSURE), "--probe", probe_file]
        cls.out = {"vertex colours": os.path.join(cls.dir, "vertex"), "lightmaps": os.path.join(cls.dir, "lightmap")}
        geo.bake(geo.example("m3"), cls.out["vertex colours"], *common)
        geo.bake(geo.example("m3"), cls.out["lightmaps"], *common, "--lightmaps", "--lightmap-res", M3_LIGHTMAP_RES)
        cls.image = {mode: render(out) for mode, out in cls.out.items()}
        cls.probed = {mode: geo.read_probe_csv(os.path.join(out, "probe.csv"))[1] for mode, out in cls.out.items()}

    def test_renders_are_not_black(self):
        for mode, image in self.image.items():
            self.assertGreater(image.mean(), 0, mode)

    def test_camera_model_matches_the_render(self):
        """Where our rays find nothing or a black surface (the occluder: Kd 0, Ke 0) POV-Ray shows
        black; where they find the light or floor that sees some of the light, light. The floor in and
        near the umbra (5% or less of the light seen; the occluder is black, so only direct light
        falls there) may show either, as vertex colours and texels spread over it. The light (Kd 0)
        shows exactly Ke / pi x exposure."""
        materials = self.scene.materials()
        black = {face.object for face in self.scene.faces
                 if not np.any(materials[face.material]["Kd"]) and not np.any(materials[face.material]["Ke"])}
        self.assertEqual(black, {"occluder"})
        expected_dark = (self.survey.object == "") | np.isin(self.survey.object, list(black))
        on_floor = (self.survey.object == "floor").reshape(-1)
        either = np.zeros(on_floor.shape, dtype=bool)
        either[on_floor] = light_visibility(self.scene, self.survey.point[on_floor]) <= 0.05
        either = either.reshape(expected_dark.shape)
        self.assertGreater(either.sum(), 20, "the camera should see the umbra")
        for mode, image in self.image.items():
            lit = image.max(axis=2) > 0
            mismatched = np.argwhere((lit == expected_dark) & ~either)
            self.assertLessEqual(len(mismatched), 2, f"{mode}: pixels where the render disagrees with the camera "
                                                     f"model: {mismatched[:10].tolist()}")
            light_pixels = self.survey.object == "light"
            interior = light_pixels.copy()
            interior[1:-1, 1:-1] = (light_pixels[1:-1, 1:-1] & light_pixels[:-2, 1:-1] & light_pixels[2:, 1:-1] &
                                    light_pixels[1:-1, :-2] & light_pixels[1:-1, 2:])
            interior[[0, -1], :] = False
            interior[:, [0, -1]] = False
            self.assertGreater(interior.sum(), 10, "the camera should see the light's emitting face")
            np.testing.assert_allclose(image[interior], materials["light"]["Ke"][0] / math.pi * EXPOSURE, rtol=0.01,
                                       err_msg=mode)

    def test_floor_pixels_show_the_baked_radiosity(self):
        for mode, image in self.image.items():
            rows, cols, radiosity, chosen = self.survey.smooth_pixels(self.probed[mode])
            radiosity = self.survey.shown(mode, self.out[mode], radiosity, chosen)
            # The gather's penumbrae step by a few percent where neighbouring leaves link other pieces
            # of the light: only the floor outside them is smooth, a fifth of it.
            self.assertGreater(len(rows), 0.2 * len(self.survey.pixels), f"{mode}: too few smooth floor pixels")
            expected = radiosity / math.pi * EXPOSURE
            error = np.abs(image[rows, cols] - expected) / expected
            worst = int(np.argmax(error.max(axis=1)))
            self.assertLessEqual(error.max(), 0.02,
                                 f"{mode}: pixel (row {rows[worst]}, column {cols[worst]}) shows "
                                 f"{image[rows[worst], cols[worst]].tolist()}, the probe gives {expected[worst].tolist()}")

    def test_shadow_under_the_occluder(self):
        """The floor under the occluder's centre lies in the umbra (by our rays to the light; by similar
        triangles the umbra is x in [0, 1], z in [-0.5, 0.5]) and renders darker than a fully lit point
        farther from the light's axis, which unoccluded would be the dimmer; and far below what it
        would show unoccluded (0.5 x Lambert's form factor to the light)."""
        light = next(face for face in self.scene.faces if face.object == "light")
        floor = next(face for face in self.scene.faces if face.object == "floor")
        reflectance = self.scene.materials()[floor.material]["Kd"][0]
        umbra, lit = np.array([0.25, 0.0, 0.0]), np.array([0.25, 0.0, 1.7])
        self.assertEqual(light_visibility(self.scene, umbra), 0)
        self.assertEqual(light_visibility(self.scene, lit), 1)
        unoccluded = {name: reflectance * geo.point_to_polygon_form_factor(p, floor.normal, light.corners)
                      for name, p in (("umbra", umbra), ("lit", lit))}
        self.assertGreater(unoccluded["umbra"], 2 * unoccluded["lit"])
        shown = {}
        for name, point in (("umbra", umbra), ("lit", lit)):
            pixel = self.survey.pixel_seeing(point, "floor")
            self.assertIsNotNone(pixel, f"the {name} point {point} is not in clear view")
            shown[name] = {mode: image[pixel][0] for mode, image in self.image.items()}
        for mode in self.image:
            self.assertGreater(shown["lit"][mode], 0, mode)
            self.assertLess(shown["umbra"][mode], shown["lit"][mode], mode)
            self.assertLess(shown["umbra"][mode], 0.05 * unoccluded["umbra"] / math.pi * EXPOSURE, mode)


class PovRayOnCornell(unittest.TestCase):
    """scene.pov of the Cornell box from examples/cornell/camera.json, in both modes."""

    @classmethod
    def setUpClass(cls):
        cls.scene = geo.ObjScene(geo.example("cornell"))
        camera_file = os.path.join(geo.SOURCE, "examples", "cornell", "camera.json")
        with open(camera_file) as f:
            cls.camera = json.load(f)
        cls.dir = os.path.join(WORK, "cornell_pov")
        os.makedirs(cls.dir)
        offset = 2 * texel_size(cls.scene, CORNELL_LIGHTMAP_RES)
        cls.survey = PixelSurvey(cls.scene, cls.camera, {"floor", "back_wall"}, offset, 2 * offset)
        # The floor beside the short block's base on the side away from the light: 15 mm out from the
        # middle of its edge (130,65)-(82,225); and the fully lit floor point in view nearest the middle.
        a, b = np.array([130.0, 0, 65]), np.array([82.0, 0, 225])
        outward = np.cross(b - a, [0, 1.0, 0])
        outward /= np.linalg.norm(outward)
        cls.beside_block = (a + b) / 2 + 15 * outward
        cls.open_floor = min((p for p in floor_grid(cls.scene, 20) if cls.survey.pixel_seeing(p, "floor") is not None
                              and light_visibility(cls.scene, p) == 1),
                             key=lambda p: np.linalg.norm(p - [278, 0, 280]))
        extra = np.array([cls.beside_block, cls.open_floor])
        probe_file = os.path.join(cls.dir, "pixels.csv")
        geo.write_probe_points(probe_file, np.concatenate([cls.survey.probe_points, extra]),
                               np.concatenate([cls.survey.probe_normals, [[0, 1.0, 0]] * 2]))
        common = ["--eps", EPS, "--pov", "--camera", camera_file, "--probe", probe_file]
        cls.out = {"vertex colours": os.path.join(cls.dir, "vertex"), "lightmaps": os.path.join(cls.dir, "lightmap")}
        geo.bake(geo.example("cornell"), cls.out["vertex colours"], *common, "--vertex-colors")
        geo.bake(geo.example("cornell"), cls.out["lightmaps"], *common, "--lightmaps", "--lightmap-res",
                 CORNELL_LIGHTMAP_RES)
        cls.image = {mode: render(out) for mode, out in cls.out.items()}
        cls.probed = {}
        for mode, out in cls.out.items():
            radiosity = geo.read_probe_csv(os.path.join(out, "probe.csv"))[1]
            cls.probed[mode] = radiosity[:-2]
        cls.extra_probed = geo.read_probe_csv(os.path.join(cls.out["vertex colours"], "probe.csv"))[1][-2:]

    def test_renders_are_not_black(self):
        seen = self.survey.object != ""
        self.assertGreater(seen.mean(), 0.9)
        for mode, image in self.image.items():
            self.assertGreater(image.mean(), 0, mode)
            # Every surface of the box receives light in every channel (green and red walls included).
            self.assertGreater(np.mean(np.all(image[seen] > 0, axis=1)), 0.99, mode)

    def test_shadow_beside_the_short_block(self):
        """The block hides most of the light from the point beside it (by our own rays to the light)
        and the render shows it darker than the fully lit open floor."""
        self.assertLess(light_visibility(self.scene, self.beside_block), 0.5)
        for mode, image in self.image.items():
            shown = {}
            for name, point in (("beside the block", self.beside_block), ("open floor", self.open_floor)):
                pixel = self.survey.pixel_seeing(point, "floor")
                self.assertIsNotNone(pixel, f"{mode}: the {name} point {point} is not in clear view")
                shown[name] = image[pixel]
            self.assertTrue(np.all(shown["beside the block"] < 0.8 * shown["open floor"]), f"{mode}: {shown}")
        self.assertTrue(np.all(self.extra_probed[0] < 0.8 * self.extra_probed[1]), self.extra_probed)

    def test_floor_and_back_wall_pixels_show_the_baked_radiosity(self):
        for mode, image in self.image.items():
            rows, cols, radiosity, chosen = self.survey.smooth_pixels(self.probed[mode])
            seen = {str(name) for name in self.survey.object[rows, cols]}
            self.assertEqual(seen, {"floor", "back_wall"}, mode)
            radiosity = self.survey.shown(mode, self.out[mode], radiosity, chosen)
            # Most of the box lies in some block's penumbra, where the gather steps by a few percent
            # between leaves: 2% of the pixels (about 40) are smooth enough to compare.
            self.assertGreater(len(rows), 0.02 * len(self.survey.pixels), f"{mode}: too few smooth pixels")
            expected = radiosity / math.pi
            error = np.abs(image[rows, cols] - expected) / expected
            worst = int(np.argmax(error.max(axis=1)))
            self.assertLessEqual(error.max(), 0.02,
                                 f"{mode}: pixel (row {rows[worst]}, column {cols[worst]}) shows "
                                 f"{image[rows[worst], cols[worst]].tolist()}, the probe gives {expected[worst].tolist()}")


def files_equal(a, b):
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


class ProbedBake:
    """A bake, then the same bake again with probes chosen from the first one's outputs: bakes are
    deterministic, so both hold the same solution (checked on the outputs the probes come from)."""

    def __init__(self, name, scene, options, choosers):
        self.first = os.path.join(WORK, name, "first")
        self.second = os.path.join(WORK, name, "second")
        geo.bake(scene, self.first, *options)
        points, normals, self.chosen = [], [], {}
        for key, choose in choosers.items():
            chosen_points, chosen_normals, plan = choose(self.first)
            self.chosen[key] = (len(points), len(points) + len(chosen_points), plan)
            points.extend(chosen_points)
            normals.extend(chosen_normals)
        probe_file = os.path.join(WORK, name, "probes.csv")
        geo.write_probe_points(probe_file, points, normals)
        geo.bake(scene, self.second, *options, "--probe", probe_file)
        probed_points, self.radiosity = geo.read_probe_csv(os.path.join(self.second, "probe.csv"))
        if len(probed_points) != len(points):
            raise AssertionError(f"probe.csv has {len(probed_points)} rows for {len(points)} points")

    def probed(self, key):
        begin, end, plan = self.chosen[key]
        return self.radiosity[begin:end], plan


def lightmapped_obj(out_dir):
    name = next(f for f in os.listdir(out_dir) if f.endswith("_lightmapped.obj"))
    return os.path.join(out_dir, name)


def image_size(path):
    image = oiio.ImageInput.open(path)
    if image is None:
        raise AssertionError(f"OpenImageIO cannot open {path}: {oiio.geterror()}")
    spec = image.spec()
    image.close()
    return spec.width, spec.height


def choose_texels(out_dir, per_side=40):
    """For about per_side^2 texels of every lightmap, spread evenly, whose footprint lies a texel or
    more inside one face of the lightmapped OBJ: the surface points of the texel's centre
    ((x+0.5)/W, 1-(row+0.5)/H) and of its four corners, by barycentric interpolation of the face's UVs."""
    scene = geo.ObjScene(lightmapped_obj(out_dir))
    points, normals, plan = [], [], []
    for obj, lightmap in scene.lightmaps.items():
        width, height = image_size(os.path.join(out_dir, lightmap))
        step = max(1, max(width, height) // per_side)
        faces = [face for face in scene.faces if face.object == obj]
        for row in range(step // 2, height, step):
            for col in range(step // 2, width, step):
                centre = np.array([(col + 0.5) / width, 1 - (row + 0.5) / height])
                half = np.array([0.5 / width, 0.5 / height])
                footprint = [centre] + [centre + half * np.array(s) for s in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
                face = next((f for f in faces if all(inside_polygon(f.uvs, p, 1.0 / min(width, height))
                                                     for p in footprint)), None)
                if face is None:
                    continue
                for uv in footprint:
                    points.append(surface_point(face, uv))
                    normals.append(face.normal)
                plan.append((obj, lightmap, row, col))
    return points, normals, plan


def surface_point(face, uv):
    """The point of a face at a UV inside it, interpolated over the fan triangle that holds it."""
    for tri in face.fan():
        a, b, c = face.uvs[list(tri)]
        matrix = np.array([b - a, c - a]).T
        s, t = np.linalg.solve(matrix, uv - a)
        if s >= -1e-9 and t >= -1e-9 and s + t <= 1 + 1e-9:
            p0, p1, p2 = face.corners[list(tri)]
            return p0 + s * (p1 - p0) + t * (p2 - p0)
    raise AssertionError(f"uv {uv} lies in no triangle of a face of {face.object}")


def check_texels(test, bake):
    """Every smooth chosen texel equals the probe at its centre within 1%; smooth: the mean of the
    probes at its corners is within 0.3% of the centre (the box filter of a near-linear function is
    its centre value) and no corner differs from it by more than 5%, or all five are black."""
    test.assertTrue(files_equal(lightmapped_obj(bake.first), lightmapped_obj(bake.second)),
                    "the two bakes' lightmapped OBJs differ")
    radiosity, plan = bake.probed("texels")
    groups = radiosity.reshape(-1, 5, 3)
    images = {}
    checked = {}
    for (obj, lightmap, row, col), group in zip(plan, groups):
        if lightmap not in images:
            images[lightmap] = read_image(os.path.join(bake.second, lightmap))
        centre, corners = group[0], group[1:]
        checked.setdefault(obj, [0, 0])
        checked[obj][1] += 1
        black = np.all(group == 0)
        if not black and not (np.all(centre > 0) and np.max(np.abs(corners.mean(axis=0) - centre) / centre) <= 0.003
                              and np.max(np.abs(corners - centre) / centre) <= 0.05):
            continue
        checked[obj][0] += 1
        texel = images[lightmap][row, col]
        test.assertTrue(np.all(np.abs(texel - centre) <= 0.01 * centre),
                        f"{lightmap} texel (row {row}, column {col}) holds {texel.tolist()}, "
                        f"the probe at its centre {centre.tolist()}")
    for obj, (smooth, candidates) in checked.items():
        test.assertGreaterEqual(smooth, min(20, candidates), f"{obj}: only {smooth} of {candidates} texels are smooth")
    return checked


def choose_vertices(out_dir, count=300):
    """Mesh vertices at least 1% of the scene's size inside an input face of the Cornell box, with
    the normal of a triangle that uses them. The PLY rounds positions to float, so a probe there lies
    up to half a float step off the vertex: only vertices whose steepest edge gradient makes that
    worth under 1e-7 of their radiosity are taken."""
    scene = geo.ObjScene(geo.example("cornell"))
    vertices, triangles = geo.read_binary_ply(os.path.join(out_dir, "mesh.ply"))
    positions = np.stack([vertices[c] for c in "xyz"], axis=1).astype(np.float64)
    radiosity = np.stack([vertices[f"radiosity_{c}"] for c in "rgb"], axis=1).astype(np.float64)
    rounding = np.linalg.norm(np.spacing(np.abs(positions).astype(np.float32)).astype(np.float64), axis=1) / 2
    rng = np.random.default_rng(2024)
    chosen, normals = [], []
    for index in rng.permutation(len(positions)):
        if len(chosen) == count:
            break
        around = triangles[np.any(triangles == index, axis=1)]
        corners = positions[around[0]]
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        normal /= np.linalg.norm(normal)
        if not any(abs((positions[index] - f.corners[0]) @ f.normal) < 1e-3 and f.normal @ normal > 0.99 and
                   inside_polygon(f.corners, positions[index], 0.01 * scene.size) for f in scene.faces):
            continue
        neighbours = np.setdiff1d(around.reshape(-1), [index])
        lengths = np.linalg.norm(positions[neighbours] - positions[index], axis=1)
        gradient = np.max(np.abs(radiosity[neighbours] - radiosity[index]) / lengths[:, None], axis=0)
        if np.all(gradient * rounding[index] <= 1e-7 * radiosity[index]):
            chosen.append(index)
            normals.append(normal)
    return list(positions[chosen]), normals, np.array(chosen)


class LightmapTexels(unittest.TestCase):
    """Texels of the lightmap EXRs against probes at the surface points their UVs name."""

    def test_m3_texels_match_probes(self):
        bake = ProbedBake("m3_lightmaps", geo.example("m3"),
                          ["--eps", EPS, "--lightmaps", "--lightmap-res", M3_LIGHTMAP_RES], {"texels": choose_texels})
        checked = check_texels(self, bake)
        self.assertEqual(set(checked), {"floor", "occluder", "light"})

    def test_cornell_texels_match_probes(self):
        checked = check_texels(self, cornell_bake())
        self.assertEqual(set(checked), set(geo.ObjScene(geo.example("cornell")).objects))

    def test_no_cornell_texel_is_black(self):
        """Every lit surface of the box is lit in every channel, gutters included; black texels lie
        only on the floor inside a block's footprint, which no light reaches (the blocks stand on it),
        and on the ceiling inside the light's, which sees only the lamp's back (it hangs 0.1 mm below);
        the light's texels hold at least its emission."""
        bake = cornell_bake()
        scene = geo.ObjScene(lightmapped_obj(bake.second))
        original = geo.ObjScene(geo.example("cornell"))
        emission = original.materials()["light"]["Ke"]
        footprints = [face.corners[:, [0, 2]] for face in original.faces
                      if face.object in ("short_block", "tall_block") and face.normal[1] > 0.9]
        self.assertEqual(len(footprints), 2)
        lamp = [face.corners[:, [0, 2]] for face in original.faces if face.object == "light"]
        self.assertEqual(len(lamp), 1)
        buried = {"floor": footprints, "ceiling": lamp}
        self.assertEqual(set(scene.lightmaps), set(scene.objects))
        for obj, lightmap in scene.lightmaps.items():
            image = read_image(os.path.join(bake.second, lightmap))
            self.assertTrue(np.all(np.isfinite(image)), lightmap)
            height, width = image.shape[:2]
            faces = [face for face in scene.faces if face.object == obj]
            margin = 3 * 560.0 / min(width, height)  # three texels of the 560 mm floor: texels straddle the edge
            unexplained = []
            for row, col in np.argwhere(np.any(image <= 0, axis=2)):
                uv = np.array([(col + 0.5) / width, 1 - (row + 0.5) / height])
                face = next((f for f in faces if inside_polygon(f.uvs, uv, 0.0)), None)
                point = surface_point(face, uv)[[0, 2]] if face is not None and obj in buried else None
                if point is None or not any(inside_polygon(fp, point, -margin) for fp in buried[obj]):
                    unexplained.append((int(row), int(col)))
            self.assertEqual(unexplained, [], f"{lightmap}: black texels outside the blocks' and the lamp's footprints")
            if obj == "light":
                self.assertTrue(np.all(image >= emission * (1 - 1e-6)), f"{lightmap}: below the emission {emission}")


_CORNELL_BAKE = None


def cornell_bake():
    """The Cornell box with lightmaps and vertex colours, probed at texels and mesh vertices."""
    global _CORNELL_BAKE
    if _CORNELL_BAKE is None:
        _CORNELL_BAKE = ProbedBake("cornell", geo.example("cornell"),
                                   ["--eps", EPS, "--lightmaps", "--lightmap-res", CORNELL_LIGHTMAP_RES,
                                    "--vertex-colors"],
                                   {"texels": choose_texels, "vertices": choose_vertices})
    return _CORNELL_BAKE


def outline_segments(scene):
    """Edges of the input faces, leaving out those inside a surface: shared by two faces of one
    object and material lying in one plane (normals within one degree), which the mesh welds."""
    edges = {}
    for index, face in enumerate(scene.faces):
        n = len(face.corners)
        for k in range(n):
            a, b = tuple(face.corners[k]), tuple(face.corners[(k + 1) % n])
            edges.setdefault(frozenset((a, b)), []).append(index)
    segments = []
    for key, owners in edges.items():
        if len(owners) == 2:
            f, g = (scene.faces[i] for i in owners)
            if f.object == g.object and f.material == g.material and f.normal @ g.normal > math.cos(math.radians(1)):
                continue
        segments.append([np.array(p) for p in key])
    return segments


def distance_to_segment(points, a, b):
    ab = b - a
    s = np.clip((points - a) @ ab / (ab @ ab), 0, 1)
    return np.linalg.norm(points - (a + s[:, None] * ab), axis=1)


class CrackFreeMesh(unittest.TestCase):
    """mesh.ply of the Cornell bake against examples/cornell/cornell.obj parsed here."""

    @classmethod
    def setUpClass(cls):
        cls.bake = cornell_bake()
        cls.vertices, cls.triangles = geo.read_binary_ply(os.path.join(cls.bake.first, "mesh.ply"))
        cls.positions = np.stack([cls.vertices[c] for c in "xyz"], axis=1).astype(np.float64)
        cls.scene = geo.ObjScene(geo.example("cornell"))

    def test_every_edge_joins_one_or_two_triangles_and_open_edges_lie_on_the_outline(self):
        tris = self.triangles
        self.assertTrue(np.all((tris >= 0) & (tris < len(self.positions))))
        self.assertTrue(np.all((tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 2] != tris[:, 0])))
        edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
        unique, uses = np.unique(edges, axis=0, return_counts=True)
        self.assertLessEqual(uses.max(), 2, f"edges used more than twice: {unique[uses > 2][:5].tolist()}")
        open_edges = unique[uses == 1]
        self.assertGreater(len(open_edges), 0)
        tolerance = 1e-6 * self.scene.size
        on_outline = np.zeros(len(open_edges), dtype=bool)
        p, q = self.positions[open_edges[:, 0]], self.positions[open_edges[:, 1]]
        for a, b in outline_segments(self.scene):
            on_outline |= (distance_to_segment(p, a, b) <= tolerance) & (distance_to_segment(q, a, b) <= tolerance)
        cracks = open_edges[~on_outline]
        self.assertEqual(len(cracks), 0, f"{len(cracks)} edges used once lie inside a surface (cracks), e.g. "
                                         f"{[self.positions[e].tolist() for e in cracks[:3]]}")

    def test_vertex_radiosity_is_finite_non_negative_and_matches_probes(self):
        radiosity = np.stack([self.vertices[f"radiosity_{c}"] for c in "rgb"], axis=1).astype(np.float64)
        self.assertTrue(np.all(np.isfinite(radiosity)))
        self.assertTrue(np.all(radiosity >= 0))
        self.assertTrue(files_equal(os.path.join(self.bake.first, "mesh.ply"), os.path.join(self.bake.second, "mesh.ply")),
                        "the two bakes' meshes differ")
        probed, chosen = self.bake.probed("vertices")
        self.assertGreaterEqual(len(chosen), 100)
        np.testing.assert_allclose(radiosity[chosen], probed, rtol=1e-6, atol=0)


BLENDER_SCRIPT = r"""
import json, sys
import bpy
gltf, ply, exr = sys.argv[sys.argv.index("--") + 1:]
result = {}
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=gltf, import_shading="FLAT")
result["gltf_objects"] = sorted(o.name for o in bpy.data.objects if o.type == "MESH")
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_mesh.ply(filepath=ply)
result["ply_vertices"] = sum(len(o.data.vertices) for o in bpy.data.objects if o.type == "MESH")
image = bpy.data.images.load(exr)
image.colorspace_settings.name = "Non-Color"
result["size"] = list(image.size)
result["channels"] = image.channels
result["pixels"] = list(image.pixels[:])
print("BLENDER_RESULT " + json.dumps(result))
"""


class BlenderReadsTheOutputs(unittest.TestCase):
    def test_blender_imports_gltf_ply_and_a_lightmap(self):
        bake = cornell_bake()
        gltf, ply = os.path.join(bake.second, "mesh.gltf"), os.path.join(bake.second, "mesh.ply")
        exr = os.path.join(bake.second, "lightmaps", "floor.exr")
        run = subprocess.run(["blender", "-b", "--factory-startup", "-noaudio", "--python-expr", BLENDER_SCRIPT,
                              "--", gltf, ply, exr], capture_output=True, text=True, timeout=600)
        lines = [line for line in run.stdout.splitlines() if line.startswith("BLENDER_RESULT ")]
        self.assertEqual(run.returncode, 0, run.stderr[-3000:])
        self.assertEqual(len(lines), 1, run.stdout[-3000:] + run.stderr[-3000:])
        result = json.loads(lines[0][len("BLENDER_RESULT "):])
        self.assertEqual(result["gltf_objects"], sorted(geo.ObjScene(geo.example("cornell")).objects))
        vertices, _ = geo.read_binary_ply(ply)
        self.assertEqual(result["ply_vertices"], len(vertices))
        ours = read_image(exr)
        height, width = ours.shape[:2]
        self.assertEqual(result["size"], [width, height])
        self.assertEqual(result["channels"], 4)
        # Blender's rows run bottom to top, RGBA.
        theirs = np.array(result["pixels"]).reshape(height, width, 4)[::-1, :, :3]
        np.testing.assert_allclose(theirs, ours, rtol=0, atol=1e-6 * max(1.0, float(ours.max())))


if __name__ == "__main__":
    unittest.main(verbosity=2)
