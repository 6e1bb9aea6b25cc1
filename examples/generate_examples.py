#!/usr/bin/python3
"""Writes Penumbra's example scenes (OBJ + MTL, one folder each under examples/) and checks them.

Conventions of Penumbra's input: OBJ `Kd` is diffuse reflectance (each channel < 1), `Ke` is emitted
radiosity (exitance); faces are one-sided and wound counter-clockwise seen from the side they light
and receive on; y is up. Every scene is rebuilt from the numbers in this file, byte for byte the
same on every run, with the standard library only:

    /usr/bin/python3 examples/generate_examples.py

After writing, the checks at the end assert that every face is planar, convex and non-degenerate,
faces the side it was meant to (walls into their room, boxes out of their volume), that no two
axis-aligned faces overlap in one plane, and that no two boxes of furniture interpenetrate.
"""

import json
import math
import os

EXAMPLES_DIR = os.path.dirname(os.path.abspath(__file__))

# Axis-aligned face directions: the key names the outward (or inward) normal of a box side.
SIDES = ("-x", "+x", "-y", "+y", "-z", "+z")


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def length(a):
    return math.sqrt(dot(a, a))


def newell_normal(corners):
    """Area-weighted normal of a polygon (length = twice its area); robust for any winding."""
    n = [0.0, 0.0, 0.0]
    for i, p in enumerate(corners):
        q = corners[(i + 1) % len(corners)]
        n[0] += (p[1] - q[1]) * (p[2] + q[2])
        n[1] += (p[2] - q[2]) * (p[0] + q[0])
        n[2] += (p[0] - q[0]) * (p[1] + q[1])
    return tuple(n)


def centroid(corners):
    k = len(corners)
    return tuple(sum(p[i] for p in corners) / k for i in range(3))


def axis_rect(side, level, lo, hi):
    """The rectangle in the plane coordinate[axis] = level, spanning lo..hi in the other two axes,
    wound so that its normal is the direction `side` (e.g. "+y" faces up)."""
    axis = "xyz".index(side[1])
    b, c = (axis + 1) % 3, (axis + 2) % 3  # e_b x e_c = e_axis, so (b, c) order winds to +axis

    def point(u, v):
        p = [0.0, 0.0, 0.0]
        p[axis], p[b], p[c] = level, u, v
        return tuple(p)

    corners = [point(lo[b], lo[c]), point(hi[b], lo[c]), point(hi[b], hi[c]), point(lo[b], hi[c])]
    return corners if side[0] == "+" else corners[::-1]


def split(lo, hi, count):
    return [lo + (hi - lo) * i / count for i in range(count + 1)]


class Face:
    def __init__(self, corners, obj, material, expect):
        self.corners = corners
        self.obj = obj
        self.material = material
        # ("into", point): the normal points towards point (a room's wall towards the room's centre);
        # ("away", point): away from it (a box's side from the box's centre);
        # ("along", vector): the normal has a positive component along vector.
        self.expect = expect


class SceneBuilder:
    def __init__(self, name, title, units="metres"):
        self.name = name
        self.title = title
        self.units = units
        self.materials = {}  # name -> (Kd, Ke), in insertion order
        self.faces = []
        self.boxes = []  # (object name, lo, hi) of solid volumes that must not interpenetrate
        self.allow_box_overlap = False

    def material(self, name, kd, ke=(0.0, 0.0, 0.0)):
        self.materials[name] = (tuple(kd), tuple(ke))
        return name

    def face(self, obj, material, corners, expect):
        # Coordinates are snapped to the digits the OBJ file keeps, so equal points share a vertex.
        snapped = [tuple(float(fmt(x)) for x in p) for p in corners]
        self.faces.append(Face(snapped, obj, material, expect))

    def rect(self, obj, material, side, level, lo, hi, expect, tiles=(1, 1)):
        """A rectangle split into tiles[0] x tiles[1] quads (along the plane's two other axes)."""
        axis = "xyz".index(side[1])
        b, c = (axis + 1) % 3, (axis + 2) % 3
        ub, uc = split(lo[b], hi[b], tiles[0]), split(lo[c], hi[c], tiles[1])
        for i in range(tiles[0]):
            for j in range(tiles[1]):
                tlo, thi = list(lo), list(hi)
                tlo[b], thi[b], tlo[c], thi[c] = ub[i], ub[i + 1], uc[j], uc[j + 1]
                self.face(obj, material, axis_rect(side, level, tlo, thi), expect)

    def box(self, obj, material, lo, hi, omit=()):
        """An axis-aligned box with outward faces; `omit` lists the sides that rest against another
        surface (a floor, a table top, a wall), which would otherwise touch it front to front."""
        centre = tuple((lo[i] + hi[i]) / 2 for i in range(3))
        for side in SIDES:
            if side in omit:
                continue
            axis = "xyz".index(side[1])
            level = hi[axis] if side[0] == "+" else lo[axis]
            self.face(obj, material, axis_rect(side, level, lo, hi), ("away", centre))
        self.boxes.append((obj, tuple(lo), tuple(hi)))

    def room_shell(self, size, materials, tiles):
        """Floor, ceiling and four walls of the room [0, size], all facing inward. `materials` and
        `tiles` map each of floor, ceiling, wall_x0, wall_x1, wall_z0, wall_z1 to a value."""
        sx, sy, sz = size
        centre = (sx / 2, sy / 2, sz / 2)
        planes = {  # object: (side its normal points to, level)
            "floor": ("+y", 0.0), "ceiling": ("-y", sy),
            "wall_x0": ("+x", 0.0), "wall_x1": ("-x", sx),
            "wall_z0": ("+z", 0.0), "wall_z1": ("-z", sz),
        }
        for obj, (side, level) in planes.items():
            self.rect(obj, materials[obj], side, level, (0, 0, 0), size, ("into", centre), tiles[obj])

    def ceiling_light(self, light_material, frame_material, lo, hi, ceiling, light="light",
                      frame="light_frame"):
        """A panel hanging from the ceiling: an emitting face at lo[1] facing down and four outward
        rim faces up to the ceiling (no top: it would lie on the ceiling)."""
        top = (hi[0], ceiling, hi[2])
        centre = ((lo[0] + hi[0]) / 2, (lo[1] + ceiling) / 2, (lo[2] + hi[2]) / 2)
        self.face(light, light_material, axis_rect("-y", lo[1], lo, top), ("along", (0, -1, 0)))
        for side in ("-x", "+x", "-z", "+z"):
            axis = "xyz".index(side[1])
            level = top[axis] if side[0] == "+" else lo[axis]
            self.face(frame, frame_material, axis_rect(side, level, lo, top), ("away", centre))
        self.boxes.append((frame, tuple(lo), top))

    def object_names(self):
        return list(dict.fromkeys(f.obj for f in self.faces))

    def faces_in_file_order(self):
        """The faces grouped by object, as the OBJ file lists them."""
        return [f for name in self.object_names() for f in self.faces if f.obj == name]

    def write(self):
        folder = os.path.join(EXAMPLES_DIR, self.name)
        os.makedirs(folder, exist_ok=True)
        header = [f"# {self.name}: {self.title}",
                  f"# Written by examples/generate_examples.py (edit that, not this). Units: {self.units}, y up."]
        mtl = header + [""]
        for name, (kd, ke) in self.materials.items():
            mtl += [f"newmtl {name}", "Kd " + fmt3(kd), "Ke " + fmt3(ke), ""]
        obj = header + [f"# {len(self.faces)} surfaces", f"mtllib {self.name}.mtl"]
        next_index = 1
        for name in self.object_names():
            faces = [f for f in self.faces if f.obj == name]
            index_of = {}  # vertices are shared within an object, not across objects
            lines = []
            for f in faces:
                for p in f.corners:
                    if p not in index_of:
                        index_of[p] = next_index + len(index_of)
                        lines.append("v " + fmt3(p))
            obj += ["", f"o {name}"] + lines
            material = None
            for f in faces:
                if f.material != material:
                    material = f.material
                    obj.append(f"usemtl {material}")
                obj.append("f " + " ".join(str(index_of[p]) for p in f.corners))
            next_index += len(index_of)
        with open(os.path.join(folder, self.name + ".obj"), "w", newline="\n") as out:
            out.write("\n".join(obj) + "\n")
        with open(os.path.join(folder, self.name + ".mtl"), "w", newline="\n") as out:
            out.write("\n".join(mtl))


def fmt(x):
    text = f"{x:.10g}"
    return "0" if text in ("-0", "0") else text


def fmt3(p):
    return " ".join(fmt(x) for x in p)


# ---------------------------------------------------------------------------------------------
# The seed paper's test scenes M1-M4 and its 938-surface environment.

def build_m1():
    s = SceneBuilder("m1", "two parallel, directly opposed unit squares one unit apart")
    s.material("receiver", (0.5, 0.5, 0.5))
    s.material("emitter", (0, 0, 0), (1, 1, 1))
    s.rect("receiver", "receiver", "+y", 0.0, (0, 0, 0), (1, 0, 1), ("along", (0, 1, 0)))
    s.rect("emitter", "emitter", "-y", 1.0, (0, 1, 0), (1, 1, 1), ("along", (0, -1, 0)))
    return s


def build_m2():
    s = SceneBuilder("m2", "two perpendicular unit squares sharing the edge x = 0, y = 0")
    s.material("floor", (0.5, 0.5, 0.5))
    s.material("wall", (0, 0, 0), (1, 1, 1))
    s.rect("floor", "floor", "+y", 0.0, (0, 0, 0), (1, 0, 1), ("along", (0, 1, 0)))
    s.rect("wall", "wall", "+x", 0.0, (0, 0, 0), (0, 1, 1), ("along", (1, 0, 0)))
    return s


def build_m3():
    s = SceneBuilder("m3", "an area light, an occluder and a receiver in three parallel planes")
    s.material("floor", (0.5, 0.5, 0.5))
    # Black, so that nothing but the floor reflects: the exact direct light is then the whole answer.
    s.material("occluder", (0.0, 0.0, 0.0))
    s.material("light", (0, 0, 0), (1, 1, 1))
    s.rect("floor", "floor", "+y", 0.0, (-2, 0, -2), (2, 0, 2), ("along", (0, 1, 0)))
    # The occluder is a down face at y = 1 and an up face just above it, back to back; the gap is
    # 1e-4 of the scene's bounding-box diagonal (the length every tolerance of Penumbra scales with).
    gap = 1e-4 * math.sqrt(4 ** 2 + 2 ** 2 + 4 ** 2)
    lo, hi = (-0.25, 0, -0.5), (0.75, 0, 0.5)  # centred 0.25 off in x: an asymmetric penumbra
    s.rect("occluder", "occluder", "-y", 1.0, lo, hi, ("along", (0, -1, 0)))
    s.rect("occluder", "occluder", "+y", 1.0 + gap, lo, hi, ("along", (0, 1, 0)))
    s.rect("light", "light", "-y", 2.0, (-0.5, 0, -0.5), (0.5, 0, 0.5), ("along", (0, -1, 0)))
    return s


def chair(s, obj, material, cx, cz, back):
    """A chair of 27 faces: seat (6), back rest on the seat's rear edge (5) and four legs (4 sides
    each). `back` is the side ("-x", "+x", "-z", "+z") the back rest stands on."""
    half, seat_top, seat_thick, leg, back_thick, back_height = 0.225, 0.45, 0.05, 0.04, 0.05, 0.45
    seat_bottom = seat_top - seat_thick

    def place(u0, u1, w0, w1, y0, y1):
        # Local u runs across the chair, w from its front to its back rest.
        sign = 1 if back[0] == "+" else -1
        if back[1] == "z":
            xs, zs = [cx + sign * u for u in (u0, u1)], [cz + sign * w for w in (w0, w1)]
        else:
            xs, zs = [cx + sign * w for w in (w0, w1)], [cz - sign * u for u in (u0, u1)]
        return (min(xs), y0, min(zs)), (max(xs), y1, max(zs))

    s.box(obj, material, *place(-half, half, -half, half, seat_bottom, seat_top))
    s.box(obj, material, *place(-half, half, half - back_thick, half, seat_top, seat_top + back_height),
          omit=("-y",))
    inset = 0.02
    for u in (-half + inset, half - inset - leg):
        for w in (-half + inset, half - inset - leg):
            s.box(obj, material, *place(u, u + leg, w, w + leg, 0.0, seat_bottom), omit=("-y", "+y"))


def table(s, obj, material, lo_x, lo_z, hi_x, hi_z, height, top_thick=0.04, leg=0.06, inset=0.05):
    """A table of 22 faces: the top (6) and four legs (4 sides each) standing on the floor."""
    s.box(obj, material, (lo_x, height - top_thick, lo_z), (hi_x, height, hi_z))
    for x in (lo_x + inset, hi_x - inset - leg):
        for z in (lo_z + inset, hi_z - inset - leg):
            s.box(obj, material, (x, 0, z), (x + leg, height - top_thick, z + leg), omit=("-y", "+y"))


def build_m4():
    s = SceneBuilder("m4", "a room with a chair and an area light")
    s.material("white", (0.7, 0.7, 0.7))
    s.material("floor", (0.5, 0.5, 0.5))
    s.material("chair", (0.4, 0.3, 0.2))
    s.material("light", (0, 0, 0), (10, 10, 10))
    materials = {"floor": "floor", "ceiling": "white", "wall_x0": "white", "wall_x1": "white",
                 "wall_z0": "white", "wall_z1": "white"}
    # Tiles along the plane's two other axes in cyclic order (y: z then x; x: y then z; z: x then y).
    tiles = {"floor": (4, 4), "ceiling": (4, 4), "wall_x0": (2, 5), "wall_x1": (2, 5),
             "wall_z0": (5, 2), "wall_z1": (5, 2)}
    s.room_shell((4.0, 2.5, 4.0), materials, tiles)
    s.ceiling_light("light", "white", (1.5, 2.45, 1.5), (2.5, 2.45, 2.5), 2.5)
    chair(s, "chair", "chair", 1.7, 2.3, "-x")
    return s


def bookshelf(s, obj, material, books_obj, book_materials, z0, books_per_shelf):
    """A bookshelf against the wall x = 0, open towards +x, 1 m wide from z0, with books standing on
    its four boards. Boards touch the side panels with their ends, so those ends are left out."""
    x0, x1, width, height, panel = 0.05, 0.40, 1.0, 1.8, 0.02
    z1 = z0 + width
    for zlo, zhi in ((z0, z0 + panel), (z1 - panel, z1)):
        s.box(obj, material, (x0, 0, zlo), (x1, height - panel, zhi), omit=("-y", "+y"))
    s.box(obj, material, (x0, height - panel, z0), (x1, height, z1))
    widths = (0.03, 0.045, 0.035, 0.05, 0.04, 0.03, 0.055)
    heights = (0.24, 0.28, 0.22, 0.30, 0.26, 0.25, 0.29)
    depths = (0.20, 0.22, 0.18, 0.24)
    book = 0
    for level, count in zip((0.08, 0.50, 0.92, 1.34), books_per_shelf):
        s.box(obj, material, (x0, level, z0 + panel), (x1, level + panel, z1 - panel),
              omit=("-z", "+z"))
        z = z0 + panel + 0.01
        for _ in range(count):
            w, h, d = widths[book % 7], heights[book % 7], depths[book % 4]
            s.box(books_obj, book_materials[book % len(book_materials)],
                  (x1 - 0.02 - d, level + panel, z), (x1 - 0.02, level + panel + h, z + w), omit=("-y",))
            z += w + 0.006
            book += 1
        assert z <= z1 - panel, f"{obj}: the books overflow a shelf"


def build_room938():
    s = SceneBuilder("room938", "a furnished room of 938 surfaces with two area lights")
    s.material("white", (0.7, 0.7, 0.7))
    s.material("floor", (0.5, 0.45, 0.4))
    s.material("wood", (0.4, 0.3, 0.2))
    s.material("fabric", (0.3, 0.35, 0.5))
    s.material("linen", (0.8, 0.8, 0.75))
    s.material("dark", (0.1, 0.1, 0.1))
    s.material("book_red", (0.6, 0.1, 0.1))
    s.material("book_green", (0.1, 0.4, 0.15))
    s.material("book_blue", (0.1, 0.15, 0.5))
    s.material("book_cream", (0.8, 0.75, 0.6))
    s.material("light", (0, 0, 0), (10, 10, 10))
    materials = {"floor": "floor", "ceiling": "white", "wall_x0": "white", "wall_x1": "white",
                 "wall_z0": "white", "wall_z1": "white"}
    tiles = {"floor": (6, 8), "ceiling": (6, 8), "wall_x0": (3, 6), "wall_x1": (3, 6),
             "wall_z0": (8, 3), "wall_z1": (8, 3)}
    s.room_shell((8.0, 3.0, 6.0), materials, tiles)
    s.ceiling_light("light", "white", (1.5, 2.95, 1.5), (2.5, 2.95, 2.1), 3.0,
                    light="light_dining", frame="light_dining_frame")
    s.ceiling_light("light", "white", (5.0, 2.95, 3.7), (6.0, 2.95, 4.3), 3.0,
                    light="light_desk", frame="light_desk_frame")

    # Dining corner: a table with two chairs on each long side.
    table(s, "dining_table", "wood", 1.2, 1.35, 2.8, 2.25, 0.75)
    for i, (cx, cz, back) in enumerate(((1.55, 1.025, "-z"), (2.45, 1.025, "-z"),
                                         (1.55, 2.575, "+z"), (2.45, 2.575, "+z"))):
        chair(s, f"dining_chair_{i + 1}", "wood", cx, cz, back)

    # Sofa against the wall z = 0 and a coffee table in front of it.
    s.box("sofa", "fabric", (3.5, 0, 0.10), (5.5, 0.25, 0.95), omit=("-y",))
    s.box("sofa", "fabric", (3.5, 0.25, 0.10), (5.5, 0.85, 0.30), omit=("-y",))
    for x in (3.5, 5.3):  # arms lean on the back rest with their rear ends
        s.box("sofa", "fabric", (x, 0.25, 0.30), (x + 0.2, 0.60, 0.95), omit=("-y", "-z"))
    for x in (3.72, 4.51):
        s.box("sofa", "linen", (x, 0.25, 0.32), (x + 0.77, 0.40, 0.93), omit=("-y",))
    table(s, "coffee_table", "wood", 4.0, 1.4, 5.0, 2.0, 0.44)

    # Bed along the wall x = 8, a nightstand with a lamp base beside it.
    s.box("bed", "wood", (5.9, 0, 0.4), (7.9, 0.3, 2.0), omit=("-y",))
    s.box("bed", "wood", (7.92, 0, 0.4), (7.98, 1.0, 2.0), omit=("-y",))
    s.box("bed", "linen", (5.95, 0.3, 0.45), (7.85, 0.5, 1.95), omit=("-y",))
    for z in (0.55, 1.25):
        s.box("bed", "linen", (7.35, 0.5, z), (7.8, 0.62, z + 0.6), omit=("-y",))
    s.box("nightstand", "wood", (7.4, 0, 2.1), (7.9, 0.5, 2.55), omit=("-y",))
    s.box("nightstand", "dark", (7.58, 0.5, 2.26), (7.72, 0.62, 2.4), omit=("-y",))

    # Wardrobe against the wall z = 6, its handles touching its front.
    s.box("wardrobe", "wood", (0.6, 0, 5.35), (1.8, 2.2, 5.95), omit=("-y",))
    for x in (1.16, 1.22):
        s.box("wardrobe", "dark", (x, 0.95, 5.31), (x + 0.02, 1.25, 5.35), omit=("+z",))

    # Desk against the wall z = 6 with a chair, a monitor and a keyboard.
    table(s, "desk", "wood", 4.6, 5.25, 6.0, 5.95, 0.76)
    chair(s, "desk_chair", "wood", 5.3, 4.95, "-z")
    s.box("desk", "dark", (5.0, 0.76, 5.7), (5.6, 1.12, 5.74), omit=("-y",))
    s.box("desk", "dark", (5.05, 0.76, 5.35), (5.5, 0.78, 5.5), omit=("-y",))

    # A curtain rail along the wall z = 0, from wall to wall.
    s.box("curtain_rail", "dark", (0.0, 2.6, 0.10), (8.0, 2.63, 0.13), omit=("-x", "+x"))

    # Two bookshelves against the wall x = 0.
    book_materials = ("book_red", "book_green", "book_blue", "book_cream")
    bookshelf(s, "bookshelf_1", "wood", "books_1", book_materials, 3.2, (10, 10, 10, 10))
    bookshelf(s, "bookshelf_2", "wood", "books_2", book_materials, 4.4, (10, 10, 10, 9))
    return s


def build_cornell():
    s = SceneBuilder("cornell", "the Cornell box (Cornell University Program of Computer Graphics data)",
                     units="millimetres")
    s.material("white", (0.885809, 0.698859, 0.666422))
    s.material("green", (0.105421, 0.37798, 0.076425))
    s.material("red", (0.570068, 0.0430135, 0.0443706))
    s.material("light", (0.78, 0.78, 0.78), tuple(math.pi * c for c in (18.387, 13.9873, 6.75357)))
    inside = (278.0, 274.4, 279.6)
    # The data table's windings are kept as published: each polygon's Newell normal was checked to
    # point at the box's centre (floor +y, ceiling -y, back wall -z, green wall +x, red wall -x,
    # light -y) by the "into" assertion below, so none needed flipping.
    walls = {
        "floor": [(552.8, 0, 0), (0, 0, 0), (0, 0, 559.2), (549.6, 0, 559.2)],
        "ceiling": [(556, 548.8, 0), (556, 548.8, 559.2), (0, 548.8, 559.2), (0, 548.8, 0)],
        "back_wall": [(549.6, 0, 559.2), (0, 0, 559.2), (0, 548.8, 559.2), (556, 548.8, 559.2)],
        "green_wall": [(0, 0, 559.2), (0, 0, 0), (0, 548.8, 0), (0, 548.8, 559.2)],
    }
    for name, corners in walls.items():
        s.face(name, "green" if name == "green_wall" else "white", corners, ("into", inside))
    red = [(552.8, 0, 0), (549.6, 0, 559.2), (556, 548.8, 559.2), (556, 548.8, 0)]  # 3.2 mm off plane
    s.face("red_wall", "red", [red[0], red[1], red[2]], ("into", inside))
    s.face("red_wall", "red", [red[0], red[2], red[3]], ("into", inside))
    # The light, 0.1 mm below the ceiling so that the two do not coincide.
    s.face("light", "light", [(343, 548.7, 227), (343, 548.7, 332), (213, 548.7, 332), (213, 548.7, 227)],
           ("along", (0, -1, 0)))
    blocks = {
        "short_block": (165.0, [(130, 65), (82, 225), (240, 272), (290, 114)]),
        "tall_block": (330.0, [(423, 247), (265, 296), (314, 456), (472, 406)]),
    }
    for name, (height, outline) in blocks.items():
        top = [(x, height, z) for x, z in outline]  # counter-clockwise seen from above: faces up
        centre = (sum(p[0] for p in top) / 4, height / 2, sum(p[2] for p in top) / 4)
        s.face(name, "white", top, ("away", centre))
        for i, p in enumerate(top):
            q = top[(i + 1) % 4]
            # Down the edge p->q of a loop wound counter-clockwise from above: the normal points out.
            s.face(name, "white", [p, (p[0], 0, p[2]), (q[0], 0, q[2]), q], ("away", centre))
    camera = {
        "units": "millimetres",
        "position": [278.0, 273.0, -800.0],
        "look_direction": [0.0, 0.0, 1.0],
        "up": [0.0, 1.0, 0.0],
        "vertical_fov_degrees": 39.3077,
    }
    return s, camera


# ---------------------------------------------------------------------------------------------
# Stability fixtures: configurations that break careless visibility and meshing code.

def build_box_on_floor():
    s = SceneBuilder("box_on_floor", "a 1 m cube without a bottom standing on a 4 m floor, lit from above")
    s.material("floor", (0.5, 0.5, 0.5))
    s.material("box", (0.5, 0.5, 0.5))
    s.material("light", (0, 0, 0), (1, 1, 1))
    s.rect("floor", "floor", "+y", 0.0, (-2, 0, -2), (2, 0, 2), ("along", (0, 1, 0)))
    s.box("box", "box", (-0.5, 0, -0.5), (0.5, 1, 0.5), omit=("-y",))
    s.rect("light", "light", "-y", 3.0, (-0.5, 0, -0.5), (0.5, 0, 0.5), ("along", (0, -1, 0)))
    return s


def build_leg_through_floor():
    s = SceneBuilder("leg_through_floor", "a thin post passing through a floor quad, lit from above")
    s.material("floor", (0.5, 0.5, 0.5))
    s.material("post", (0.5, 0.5, 0.5))
    s.material("light", (0, 0, 0), (1, 1, 1))
    s.rect("floor", "floor", "+y", 0.0, (-2, 0, -2), (2, 0, 2), ("along", (0, 1, 0)))
    s.box("post", "post", (-0.05, -0.5, -0.05), (0.05, 1.0, 0.05), omit=("-y",))
    s.rect("light", "light", "-y", 2.0, (-0.5, 0, -0.5), (0.5, 0, 0.5), ("along", (0, -1, 0)))
    return s


def unit_cube_faces(s, material_of):
    centre = (0.5, 0.5, 0.5)
    planes = {"top": ("-y", 1.0), "bottom": ("+y", 0.0), "side_x0": ("+x", 0.0),
              "side_x1": ("-x", 1.0), "side_z0": ("+z", 0.0), "side_z1": ("-z", 1.0)}
    for obj, (side, level) in planes.items():
        s.rect(obj, material_of(obj), side, level, (0, 0, 0), (1, 1, 1), ("into", centre))


def build_furnace_box():
    s = SceneBuilder("furnace_box", "a closed unit cube, every face Kd 0.9 and Ke 1, facing inward")
    s.material("furnace", (0.9, 0.9, 0.9), (1, 1, 1))
    unit_cube_faces(s, lambda obj: "furnace")
    return s


def build_cube_top_emitter():
    s = SceneBuilder("cube_top_emitter", "a closed unit cube, Kd 0.5, only the top emits Ke 1")
    s.material("emitter", (0.5, 0.5, 0.5), (1, 1, 1))
    s.material("wall", (0.5, 0.5, 0.5))
    unit_cube_faces(s, lambda obj: "emitter" if obj == "top" else "wall")
    return s


# ---------------------------------------------------------------------------------------------
# Checks.

def read_obj(path):
    """(object, material, corners) of every face of a written OBJ file."""
    positions, faces, obj, material = [], [], None, None
    with open(path) as lines:
        for line in lines:
            words = line.split()
            if not words or words[0].startswith("#"):
                continue
            if words[0] == "v":
                positions.append(tuple(float(x) for x in words[1:4]))
            elif words[0] == "o":
                obj = words[1]
            elif words[0] == "usemtl":
                material = words[1]
            elif words[0] == "f":
                faces.append((obj, material, [positions[int(i) - 1] for i in words[1:]]))
    return faces


def read_mtl(path):
    materials, name = {}, None
    with open(path) as lines:
        for line in lines:
            words = line.split()
            if words and words[0] == "newmtl":
                name = words[1]
                materials[name] = {}
            elif words and words[0] in ("Kd", "Ke"):
                materials[name][words[0]] = tuple(float(x) for x in words[1:4])
    return materials


def check(scene):
    """Checks the files as written, against the intent recorded while building the scene."""
    folder = os.path.join(EXAMPLES_DIR, scene.name)
    written = read_obj(os.path.join(folder, scene.name + ".obj"))
    materials = read_mtl(os.path.join(folder, scene.name + ".mtl"))
    assert len(written) == len(scene.faces), f"{scene.name}: face count differs from the file"
    for f, (obj, material, corners) in zip(scene.faces_in_file_order(), written):
        assert (obj, material) == (f.obj, f.material) and material in materials, f"{scene.name}: {obj}"
        assert all(length(sub(p, q)) <= 1e-9 * max(1.0, length(q)) for p, q in zip(corners, f.corners))
        f.corners = corners
    for m in materials.values():
        assert all(0 <= c < 1 for c in m["Kd"]) and all(c >= 0 for c in m["Ke"]), f"{scene.name}: material"
    lo = [min(p[i] for f in scene.faces for p in f.corners) for i in range(3)]
    hi = [max(p[i] for f in scene.faces for p in f.corners) for i in range(3)]
    size = length(sub(hi, lo))
    for f in scene.faces:
        where = f"{scene.name}/{f.obj} {f.corners}"
        assert len(f.corners) in (3, 4), f"{where}: not a triangle or quad"
        n = newell_normal(f.corners)
        assert length(n) / 2 > 1e-10 * size * size, f"{where}: degenerate"
        unit = tuple(c / length(n) for c in n)
        c = centroid(f.corners)
        for i, p in enumerate(f.corners):
            assert abs(dot(sub(p, c), unit)) <= 1e-9 * size, f"{where}: not planar"
            q, r = f.corners[(i + 1) % len(f.corners)], f.corners[(i + 2) % len(f.corners)]
            assert length(sub(q, p)) > 1e-9 * size, f"{where}: repeated corner"
            assert dot(cross(sub(q, p), sub(r, q)), unit) > 0, f"{where}: not convex"
        kind, target = f.expect
        if kind == "into":
            assert dot(unit, sub(target, c)) > 0, f"{where}: does not face into the room"
        elif kind == "away":
            assert dot(unit, sub(c, target)) > 0, f"{where}: does not face out of its box"
        else:
            assert dot(unit, target) > 0, f"{where}: faces the wrong way"
    check_no_coplanar_overlap(scene, size)
    check_boxes_apart(scene, lo, hi, size)


def axis_aligned_key(corners, size):
    """(axis, level, (min, max) of the two other axes) when the face is an axis-aligned rectangle."""
    for axis in range(3):
        if max(p[axis] for p in corners) - min(p[axis] for p in corners) <= 1e-9 * size:
            others = [i for i in range(3) if i != axis]
            box = tuple((min(p[i] for p in corners), max(p[i] for p in corners)) for i in others)
            area = (box[0][1] - box[0][0]) * (box[1][1] - box[1][0])
            if len(corners) == 4 and abs(area - length(newell_normal(corners)) / 2) <= 1e-9 * size * size:
                return axis, round(corners[0][axis] / size, 9), box
    return None


def check_no_coplanar_overlap(scene, size):
    """Two faces overlapping in one plane either duplicate each other or touch front to front."""
    by_plane = {}
    for f in scene.faces:
        key = axis_aligned_key(f.corners, size)
        if key:
            by_plane.setdefault(key[:2], []).append((key[2], f))
    for faces in by_plane.values():
        for i, (a, fa) in enumerate(faces):
            for b, fb in faces[i + 1:]:
                overlap = [min(a[k][1], b[k][1]) - max(a[k][0], b[k][0]) for k in range(2)]
                assert min(overlap) <= 1e-9 * size, (
                    f"{scene.name}: {fa.obj} and {fb.obj} overlap in one plane at {fa.corners}")


def check_boxes_apart(scene, lo, hi, size):
    """Solid boxes may touch but not interpenetrate, and stay inside the scene's bounds."""
    if scene.allow_box_overlap:
        return
    eps = 1e-9 * size
    for i, (na, alo, ahi) in enumerate(scene.boxes):
        assert all(alo[k] >= lo[k] - eps and ahi[k] <= hi[k] + eps for k in range(3)), (
            f"{scene.name}: {na} sticks out of the scene")
        for nb, blo, bhi in scene.boxes[i + 1:]:
            overlap = [min(ahi[k], bhi[k]) - max(alo[k], blo[k]) for k in range(3)]
            assert min(overlap) <= eps, f"{scene.name}: {na} {alo}-{ahi} and {nb} {blo}-{bhi} intersect"


def main():
    cornell, camera = build_cornell()
    scenes = [build_m1(), build_m2(), build_m3(), build_m4(), build_room938(), cornell,
              build_box_on_floor(), build_leg_through_floor(), build_furnace_box(),
              build_cube_top_emitter()]
    for scene in scenes:
        scene.write()
    with open(os.path.join(EXAMPLES_DIR, "cornell", "camera.json"), "w", newline="\n") as out:
        out.write("{\n" + ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in camera.items()) + "\n}\n")
    for scene in scenes:
        check(scene)
        print(f"{scene.name}: {len(scene.faces)} surfaces; objects: {', '.join(scene.object_names())}")


if __name__ == "__main__":
    main()
