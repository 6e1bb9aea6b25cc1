"""Independent readers and geometry for checking bake outputs: OBJ/MTL, binary PLY and probe CSVs
parsed here, a pinhole camera, and rays cast against the scene's own faces."""
import csv
import math
import os
import subprocess

import numpy as np

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]


def example(name):
    return os.path.join(SOURCE, "examples", name, name + ".obj")


def bake(scene, out, *options, timeout=600):
    """Runs penumbra bake, fails with its stderr when it does not succeed, and returns its stderr."""
    result = subprocess.run([CLI, "bake", scene, "-o", out, "--progress", "plain", *options],
                            capture_output=True, text=True, timeout=timeout)
    if result.returncode != 0:
        raise AssertionError(f"penumbra bake {scene} failed ({result.returncode}): {result.stderr}")
    return result.stderr


class ObjFace:
    def __init__(self, obj, material, corners, uvs):
        self.object = obj
        self.material = material
        self.corners = np.array(corners, dtype=float)  # counter-clockwise seen from the front
        self.uvs = np.array(uvs, dtype=float) if uvs else None
        normal = np.zeros(3)
        for i in range(len(corners)):  # Newell's normal
            a, b = self.corners[i], self.corners[(i + 1) % len(corners)]
            normal += np.cross(a, b)
        self.normal = normal / np.linalg.norm(normal)

    def fan(self):
        """Triangles (0, k, k+1) as corner indices; faces are planar and convex."""
        return [(0, k, k + 1) for k in range(1, len(self.corners) - 1)]


class ObjScene:
    """The faces of an OBJ with their object, material and (when present) UVs, plus each object's
    lightmap named in a `# lightmap FILE` comment, as the lightmapped OBJ writes them."""

    def __init__(self, path):
        self.faces = []
        self.lightmaps = {}
        self.mtl = None
        vertices, uvs = [], []
        obj, material = os.path.splitext(os.path.basename(path))[0], None
        with open(path) as f:
            for line in f:
                fields = line.split()
                if not fields:
                    continue
                if fields[0] == "v":
                    vertices.append([float(x) for x in fields[1:4]])
                elif fields[0] == "vt":
                    uvs.append([float(x) for x in fields[1:3]])
                elif fields[0] == "o":
                    obj = " ".join(fields[1:])
                elif fields[0] == "usemtl":
                    material = fields[1]
                elif fields[0] == "mtllib":
                    self.mtl = os.path.join(os.path.dirname(path), fields[1])
                elif fields[:2] == ["#", "lightmap"]:
                    self.lightmaps[obj] = fields[2]
                elif fields[0] == "f":
                    refs = [r.split("/") for r in fields[1:]]
                    corners = [vertices[int(r[0]) - 1] for r in refs]
                    face_uvs = [uvs[int(r[1]) - 1] for r in refs] if all(len(r) > 1 and r[1] for r in refs) else None
                    self.faces.append(ObjFace(obj, material, corners, face_uvs))
        self.objects = list(dict.fromkeys(face.object for face in self.faces))
        corners = np.concatenate([face.corners for face in self.faces])
        self.size = float(np.linalg.norm(corners.max(axis=0) - corners.min(axis=0)))

    def materials(self):
        """{material: {"Kd": rgb, "Ke": rgb}} of the MTL, zero where a line is absent."""
        materials, name = {}, None
        with open(self.mtl) as f:
            for line in f:
                fields = line.split()
                if fields[:1] == ["newmtl"]:
                    name = fields[1]
                    materials[name] = {"Kd": np.zeros(3), "Ke": np.zeros(3)}
                elif fields[:1] in (["Kd"], ["Ke"]):
                    materials[name][fields[0]] = np.array([float(x) for x in fields[1:4]])
        return materials

    def triangles(self):
        """(corners (N,3,3), face index (N,)) of the fans of every face."""
        corners, owner = [], []
        for index, face in enumerate(self.faces):
            for tri in face.fan():
                corners.append(face.corners[list(tri)])
                owner.append(index)
        return np.array(corners), np.array(owner)


def cast_rays(scene, origins, directions):
    """First hit of each ray on the scene's faces (both sides, as a renderer shows them):
    (distance, face index, point); face -1 and distance inf where a ray hits nothing."""
    tris, owner = scene.triangles()
    origins = np.broadcast_to(origins, directions.shape)
    best = np.full(len(directions), np.inf)
    face = np.full(len(directions), -1)
    for tri, index in zip(tris, owner):  # Moeller-Trumbore, one triangle against all rays
        e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
        p = np.cross(directions, e2)
        det = p @ e1
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = origins - tri[0]
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = np.einsum("ij,ij->i", directions, q) * inv
        t = (q @ e2) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t < best)
        best[hit] = t[hit]
        face[hit] = index
    points = origins + np.where(np.isfinite(best), best, 0.0)[:, None] * directions
    return best, face, points


class PinholeCamera:
    """The camera JSON's view: position, look_direction, up and vertical field of view, a square
    pixel grid, row 0 at the top, +right = look x up in the scene's right-handed frame."""

    def __init__(self, camera, width, height):
        self.position = np.array(camera["position"], dtype=float)
        forward = np.array(camera["look_direction"], dtype=float)
        self.forward = forward / np.linalg.norm(forward)
        right = np.cross(self.forward, np.array(camera["up"], dtype=float))
        self.right = right / np.linalg.norm(right)
        self.up = np.cross(self.right, self.forward)
        self.half_height = math.tan(math.radians(camera["vertical_fov_degrees"]) / 2)
        self.width, self.height = width, height
        self.half_width = self.half_height * width / height

    def pixel_rays(self):
        """Unit direction through every pixel centre, shape (height, width, 3)."""
        cols = (np.arange(self.width) + 0.5) / self.width * 2 - 1
        rows = 1 - (np.arange(self.height) + 0.5) / self.height * 2
        x, y = np.meshgrid(cols * self.half_width, rows * self.half_height)
        d = self.forward + x[..., None] * self.right + y[..., None] * self.up
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def project(self, point):
        """(column, row) of a scene point in continuous pixel units (pixel centres at k + 0.5)."""
        d = np.asarray(point, dtype=float) - self.position
        depth = d @ self.forward
        x = (d @ self.right) / depth / self.half_width
        y = (d @ self.up) / depth / self.half_height
        return (x + 1) / 2 * self.width, (1 - y) / 2 * self.height


def write_probe_points(path, points, normals):
    with open(path, "w") as f:
        f.write("x,y,z,nx,ny,nz\n")
        for p, n in zip(points, normals):
            f.write(",".join(repr(float(c)) for c in (*p, *n)) + "\n")


def read_probe_csv(path):
    """(points (N,3), radiosity (N,3)) of OUTDIR/probe.csv."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    points = np.array([[float(r["x"]), float(r["y"]), float(r["z"])] for r in rows])
    radiosity = np.array([[float(r["r"]), float(r["g"]), float(r["b"])] for r in rows])
    return points, radiosity


def read_binary_ply(path):
    """(vertex record array, triangles (M,3)) of a binary little-endian PLY with triangle faces."""
    types = {"float": "<f4", "double": "<f8", "uchar": "u1", "char": "i1", "int": "<i4", "uint": "<u4",
             "short": "<i2", "ushort": "<u2"}
    with open(path, "rb") as f:
        if f.readline().strip() != b"ply":
            raise AssertionError(f"{path} is not a PLY file")
        elements, current = [], None
        while True:
            line = f.readline().decode("ascii").split()
            if line[0] == "format" and line[1] != "binary_little_endian":
                raise AssertionError(f"{path}: format {line[1]}")
            if line[0] == "element":
                current = [line[1], int(line[2]), []]
                elements.append(current)
            elif line[0] == "property":
                current[2].append(line[1:])
            elif line[0] == "end_header":
                break
        body = f.read()
    (_, vertex_count, vertex_props), (_, face_count, face_props) = elements
    vertex_dtype = np.dtype([(p[1], types[p[0]]) for p in vertex_props])
    vertices = np.frombuffer(body, dtype=vertex_dtype, count=vertex_count)
    kind, count_type, index_type, _ = face_props[0]
    if kind != "list":
        raise AssertionError(f"{path}: faces are not vertex lists")
    face_dtype = np.dtype([("n", types[count_type]), ("v", types[index_type], 3)])
    faces = np.frombuffer(body, dtype=face_dtype, count=face_count, offset=vertex_dtype.itemsize * vertex_count)
    if not np.all(faces["n"] == 3):
        raise AssertionError(f"{path}: a face is not a triangle")
    if vertex_dtype.itemsize * vertex_count + face_dtype.itemsize * face_count != len(body):
        raise AssertionError(f"{path}: the body's length disagrees with its header")
    return vertices, faces["v"].astype(np.int64)


def point_to_polygon_form_factor(point, normal, polygon):
    """Lambert's contour integral from a point to a polygon wholly above its tangent plane."""
    total = 0.0
    for i in range(len(polygon)):
        a, b = polygon[i] - point, polygon[(i + 1) % len(polygon)] - point
        cross = np.cross(a, b)
        norm = np.linalg.norm(cross)
        total += math.atan2(norm, a @ b) * (normal @ cross) / norm
    return abs(total) / (2 * math.pi)
