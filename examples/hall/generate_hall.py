#!/usr/bin/python3
"""Writes a furnished hall of about N triangles (hall.obj + hall.mtl), the same bytes for the same seed.

    /usr/bin/python3 examples/hall/generate_hall.py --triangles 100000 --seed 1 -o out/hall100k

The hall is a closed room (floor, four walls and a ceiling, tiled, facing in) on a grid of 3 m cells.
Each cell holds a table (a top on four legs) with four chairs (seat, four legs, back rest) and an
emitting panel in the ceiling above it. Shelf units (two sides, six boards, a back) stand against the
walls, their books (boxes of varied size and colour) standing on the lower five boards. Every piece is
a closed box wound counter-clockwise seen from outside (the room's shell from inside). The triangle
count grows with the number of cells, shelf units and books: cells take about 45% of it, the shell a
little, and books fill the rest to within a book (12 triangles) of N. Units are metres, y is up.
"""

import argparse
import os

import numpy as np

CELL = 3.0            # side of the square cell holding one table and its chairs
MARGIN = 1.2          # between the walls and the grid of cells, where the shelves stand
HEIGHT = 3.2          # of the hall
TILE = 3.0            # the shell's tiles are at most this wide
CELL_TRIANGLES = (5 + 4 * 6 + 1) * 12   # table, four chairs, ceiling light: boxes of 12 triangles
SHELF_BOXES = 2 + 6 + 1                 # sides, boards, back
SHELF_WIDTH, SHELF_DEPTH, SHELF_GAP = 1.0, 0.35, 0.05
CORNER_CLEARANCE = 0.5                  # no shelf nearer a corner, so perpendicular shelves never meet
BOARD_LEVELS = [0.06 + 0.38 * k for k in range(6)]   # bottoms of the boards; books on the lower five
BOARD_THICKNESS = 0.02
SIDE_THICKNESS = 0.02
BACK_THICKNESS = 0.01
BOOK_THICKNESS = (0.02, 0.05)
BOOK_GAP = 0.002
# Books that always fit on one board however thick they come out: ⌊inner width / thickest book⌋.
BOOKS_PER_BOARD = int((SHELF_WIDTH - 2 * SIDE_THICKNESS) // (BOOK_THICKNESS[1] + BOOK_GAP))
BOOKS_PER_SHELF = 5 * BOOKS_PER_BOARD

MATERIALS = [
    ("floor", (0.5, 0.45, 0.4), None),
    ("wall", (0.7, 0.7, 0.7), None),
    ("ceiling", (0.8, 0.8, 0.8), None),
    ("light", (0.0, 0.0, 0.0), (10.0, 10.0, 10.0)),
    ("light_frame", (0.7, 0.7, 0.7), None),
    ("table_wood", (0.4, 0.3, 0.2), None),
    ("shelf_wood", (0.45, 0.35, 0.25), None),
    ("fabric_blue", (0.3, 0.35, 0.5), None),
    ("fabric_green", (0.3, 0.45, 0.3), None),
    ("fabric_grey", (0.4, 0.4, 0.4), None),
    ("book_red", (0.6, 0.1, 0.1), None),
    ("book_green", (0.1, 0.45, 0.15), None),
    ("book_blue", (0.1, 0.2, 0.55), None),
    ("book_yellow", (0.75, 0.65, 0.2), None),
    ("book_white", (0.8, 0.8, 0.75), None),
    ("book_black", (0.08, 0.08, 0.08), None),
    ("book_brown", (0.4, 0.25, 0.12), None),
    ("book_purple", (0.4, 0.15, 0.45), None),
]
FABRICS = ["fabric_blue", "fabric_green", "fabric_grey"]
BOOK_COLOURS = [name for name, _, _ in MATERIALS if name.startswith("book_")]

# A box's corners, index i + 2j + 4k for (x, y, z) = (lo or hi by i, j, k), and its faces as quads
# wound counter-clockwise seen from outside, in the order -x, +x, -y, +y, -z, +z.
BOX_FACES = [(0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)]


class Mesh:
    """Vertices and triangles grouped by object, each triangle with its material."""

    def __init__(self):
        self.vertices = []       # (x, y, z)
        self.objects = []        # (name, [(material, (a, b, c)), ...]), vertex indices from 0

    def begin(self, name):
        self.objects.append((name, []))

    def box(self, lo, hi, material, bottom_material=None):
        base = len(self.vertices)
        for k in range(2):
            for j in range(2):
                for i in range(2):
                    self.vertices.append((hi[0] if i else lo[0], hi[1] if j else lo[1], hi[2] if k else lo[2]))
        faces = self.objects[-1][1]
        for side, (a, b, c, d) in enumerate(BOX_FACES):
            face_material = bottom_material if side == 2 and bottom_material else material
            faces.append((face_material, (base + a, base + b, base + c)))
            faces.append((face_material, (base + a, base + c, base + d)))

    def quad(self, corners, material):
        """Adds a quad given by vertex indices, counter-clockwise seen from its front."""
        a, b, c, d = corners
        self.objects[-1][1].extend([(material, (a, b, c)), (material, (a, c, d))])

    def triangle_count(self):
        return sum(len(faces) for _, faces in self.objects)


def shell(mesh, width, depth):
    """The room's floor, walls and ceiling, tiled, facing in, sharing the vertices of every edge."""
    xs = np.linspace(0.0, width, int(np.ceil(width / TILE)) + 1)
    zs = np.linspace(0.0, depth, int(np.ceil(depth / TILE)) + 1)
    index = {}
    for level, y in enumerate((0.0, HEIGHT)):
        for i, x in enumerate(xs):
            for k, z in enumerate(zs):
                index[level, i, k] = len(mesh.vertices)
                mesh.vertices.append((float(x), y, float(z)))
    nx, nz = len(xs) - 1, len(zs) - 1
    mesh.begin("floor")
    for i in range(nx):
        for k in range(nz):
            mesh.quad((index[0, i, k], index[0, i, k + 1], index[0, i + 1, k + 1], index[0, i + 1, k]), "floor")
    mesh.begin("ceiling")
    for i in range(nx):
        for k in range(nz):
            mesh.quad((index[1, i, k], index[1, i + 1, k], index[1, i + 1, k + 1], index[1, i, k + 1]), "ceiling")
    mesh.begin("wall_z0")
    for i in range(nx):
        mesh.quad((index[0, i, 0], index[0, i + 1, 0], index[1, i + 1, 0], index[1, i, 0]), "wall")
    mesh.begin("wall_z1")
    for i in range(nx):
        mesh.quad((index[0, i + 1, nz], index[0, i, nz], index[1, i, nz], index[1, i + 1, nz]), "wall")
    mesh.begin("wall_x0")
    for k in range(nz):
        mesh.quad((index[0, 0, k + 1], index[0, 0, k], index[1, 0, k], index[1, 0, k + 1]), "wall")
    mesh.begin("wall_x1")
    for k in range(nz):
        mesh.quad((index[0, nx, k], index[0, nx, k + 1], index[1, nx, k + 1], index[1, nx, k]), "wall")


def table_with_chairs(mesh, rng, number, cx, cz):
    mesh.begin(f"table_{number}")
    top_y, half_x, half_z, leg = 0.71, 0.8, 0.45, 0.06
    mesh.box((cx - half_x, top_y, cz - half_z), (cx + half_x, top_y + 0.04, cz + half_z), "table_wood")
    for sx in (-1, 1):
        for sz in (-1, 1):
            x = cx + sx * (half_x - 0.05 - leg / 2)
            z = cz + sz * (half_z - 0.05 - leg / 2)
            mesh.box((x - leg / 2, 0.0, z - leg / 2), (x + leg / 2, top_y, z + leg / 2), "table_wood")
    for chair, (sx, sz) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
        fabric = FABRICS[int(rng.integers(len(FABRICS)))]
        x = cx + sx * 0.4 + float(rng.uniform(-0.05, 0.05))
        z = cz + sz * (half_z + 0.1 + 0.225 + float(rng.uniform(0.0, 0.1)))
        chair_at(mesh, f"chair_{number}_{chair + 1}", x, z, sz, fabric)


def chair_at(mesh, name, x, z, back_side, fabric):
    """A chair centred at (x, z) whose back rest is on the side back_side (-1 or +1) of z."""
    mesh.begin(name)
    half, seat_y, leg = 0.225, 0.42, 0.04
    mesh.box((x - half, seat_y, z - half), (x + half, seat_y + 0.05, z + half), fabric)
    for sx in (-1, 1):
        for sz in (-1, 1):
            lx, lz = x + sx * (half - leg / 2), z + sz * (half - leg / 2)
            mesh.box((lx - leg / 2, 0.0, lz - leg / 2), (lx + leg / 2, seat_y, lz + leg / 2), fabric)
    back_z = z + back_side * (half - 0.025)
    mesh.box((x - half, seat_y + 0.05, back_z - 0.025), (x + half, 0.95, back_z + 0.025), fabric)


def ceiling_light(mesh, number, cx, cz):
    mesh.begin(f"light_{number}")
    mesh.box((cx - 0.6, HEIGHT - 0.04, cz - 0.3), (cx + 0.6, HEIGHT, cz + 0.3), "light_frame", bottom_material="light")


def shelf_slots(width, depth):
    """Where shelf units stand: (wall, offset of the unit's start along the wall), wall by wall."""
    slots = []
    for wall, length in (("z0", width), ("z1", width), ("x0", depth), ("x1", depth)):
        usable = length - 2 * CORNER_CLEARANCE
        count = int((usable + SHELF_GAP) // (SHELF_WIDTH + SHELF_GAP))
        start = CORNER_CLEARANCE + (usable - count * (SHELF_WIDTH + SHELF_GAP) + SHELF_GAP) / 2
        slots.extend((wall, start + s * (SHELF_WIDTH + SHELF_GAP)) for s in range(count))
    return slots


def wall_frame(wall, offset, width, depth):
    """Maps a box given along a wall (u along it from offset, y up, v out from it) to the hall's axes."""
    def to_hall(lo, hi):
        (u0, y0, v0), (u1, y1, v1) = lo, hi
        u0, u1 = offset + u0, offset + u1
        if wall == "z0":
            return (u0, y0, v0), (u1, y1, v1)
        if wall == "z1":
            return (u0, y0, depth - v1), (u1, y1, depth - v0)
        if wall == "x0":
            return (v0, y0, u0), (v1, y1, u1)
        return (width - v1, y0, u0), (width - v0, y1, u1)
    return to_hall


def shelf_with_books(mesh, rng, number, to_hall, books):
    mesh.begin(f"shelf_{number}")
    top = BOARD_LEVELS[-1] + BOARD_THICKNESS
    inner0, inner1 = SIDE_THICKNESS, SHELF_WIDTH - SIDE_THICKNESS
    mesh.box(*to_hall((0.0, 0.0, 0.0), (SIDE_THICKNESS, top, SHELF_DEPTH)), "shelf_wood")
    mesh.box(*to_hall((inner1, 0.0, 0.0), (SHELF_WIDTH, top, SHELF_DEPTH)), "shelf_wood")
    mesh.box(*to_hall((inner0, 0.0, 0.0), (inner1, top, BACK_THICKNESS)), "shelf_wood")
    for level in BOARD_LEVELS:
        mesh.box(*to_hall((inner0, level, BACK_THICKNESS), (inner1, level + BOARD_THICKNESS, SHELF_DEPTH)), "shelf_wood")
    for board in range(5):
        on_board = min(BOOKS_PER_BOARD, -(-books // (5 - board)))  # spread over the boards left
        books -= on_board
        if on_board == 0:
            break
        mesh.begin(f"books_{number}_{board + 1}")
        base = BOARD_LEVELS[board] + BOARD_THICKNESS
        u = inner0 + BOOK_GAP
        for _ in range(on_board):
            thickness = float(rng.uniform(*BOOK_THICKNESS))
            height = float(rng.uniform(0.18, 0.32))
            reach = float(rng.uniform(0.15, 0.25))
            colour = BOOK_COLOURS[int(rng.integers(len(BOOK_COLOURS)))]
            mesh.box(*to_hall((u, base, BACK_THICKNESS), (u + thickness, base + height, BACK_THICKNESS + reach)), colour)
            u += thickness + BOOK_GAP


def plan(triangles):
    """Cells (nx, nz), shelf units and books that make about `triangles` triangles."""
    cells = max(1, round(0.45 * triangles / CELL_TRIANGLES))
    while True:
        nx = max(1, round(np.sqrt(cells)))
        nz = -(-cells // nx)
        width, depth = nx * CELL + 2 * MARGIN, nz * CELL + 2 * MARGIN
        tiles_x, tiles_z = int(np.ceil(width / TILE)), int(np.ceil(depth / TILE))
        fixed = nx * nz * CELL_TRIANGLES + 4 * tiles_x * tiles_z + 4 * (tiles_x + tiles_z)
        rest = max(0, triangles - fixed)
        slots = len(shelf_slots(width, depth))
        # About 20 books per unit where there is room; more units than that only where books run out of room.
        per_unit = (SHELF_BOXES + 20) * 12
        units = min(slots, max(1, rest // per_unit))
        units = max(units, min(slots, -(-rest // ((SHELF_BOXES + BOOKS_PER_SHELF) * 12))))
        books = max(0, (rest - units * SHELF_BOXES * 12) // 12)
        if books <= units * BOOKS_PER_SHELF:
            return nx, nz, width, depth, units, books
        cells += max(1, cells // 20)  # the walls cannot hold the books: a larger hall


def build(triangles, seed):
    rng = np.random.default_rng(seed)
    nx, nz, width, depth, units, books = plan(triangles)
    mesh = Mesh()
    shell(mesh, width, depth)
    for i in range(nx):
        for k in range(nz):
            number = i * nz + k + 1
            cx = MARGIN + (i + 0.5) * CELL
            cz = MARGIN + (k + 0.5) * CELL
            ceiling_light(mesh, number, cx, cz)
            jitter_x, jitter_z = rng.uniform(-0.2, 0.2, size=2)
            table_with_chairs(mesh, rng, number, cx + float(jitter_x), cz + float(jitter_z))
    slots = shelf_slots(width, depth)
    # Spread the units over the walls evenly, the books over the units evenly.
    chosen = [slots[(s * len(slots)) // units] for s in range(units)]
    for number, (wall, offset) in enumerate(chosen, start=1):
        share = books // units + (1 if number <= books % units else 0)
        shelf_with_books(mesh, rng, number, wall_frame(wall, offset, width, depth), share)
    return mesh


def write(mesh, directory, triangles, seed):
    os.makedirs(directory, exist_ok=True)
    with open(os.path.join(directory, "hall.mtl"), "w", encoding="ascii", newline="\n") as mtl:
        mtl.write("# hall: materials of a generated furnished hall (examples/hall/generate_hall.py)\n")
        for name, kd, ke in MATERIALS:
            mtl.write(f"\nnewmtl {name}\nKd {kd[0]:g} {kd[1]:g} {kd[2]:g}\n")
            if ke:
                mtl.write(f"Ke {ke[0]:g} {ke[1]:g} {ke[2]:g}\n")
    vertices = np.round(np.asarray(mesh.vertices, dtype=np.float64), 5) + 0.0  # + 0.0 turns -0 into 0
    lines = [f"# hall: {mesh.triangle_count()} triangles, written by examples/hall/generate_hall.py "
             f"--triangles {triangles} --seed {seed}\n",
             "# Units: metres, y up. Every object is closed and wound counter-clockwise seen from outside;\n",
             "# the shell (floor, walls, ceiling) faces into the hall.\n",
             "mtllib hall.mtl\n"]
    lines.extend(f"v {x:.5f} {y:.5f} {z:.5f}\n" for x, y, z in vertices.tolist())
    for name, faces in mesh.objects:
        lines.append(f"o {name}\n")
        current = None
        for material, (a, b, c) in faces:
            if material != current:
                lines.append(f"usemtl {material}\n")
                current = material
            lines.append(f"f {a + 1} {b + 1} {c + 1}\n")
    with open(os.path.join(directory, "hall.obj"), "w", encoding="ascii", newline="\n") as obj:
        obj.write("".join(lines))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--triangles", type=int, default=10000, help="about this many triangles (1,000 to 1,000,000)")
    parser.add_argument("--seed", type=int, default=1, help="seeds the sizes, colours and placements")
    parser.add_argument("-o", "--output", required=True, help="folder for hall.obj and hall.mtl")
    args = parser.parse_args()
    if not 1000 <= args.triangles <= 1000000:
        parser.error(f"--triangles {args.triangles} must be in 1000..1000000")
    mesh = build(args.triangles, args.seed)
    write(mesh, args.output, args.triangles, args.seed)
    print(f"{os.path.join(args.output, 'hall.obj')}: {mesh.triangle_count()} triangles, {len(mesh.objects)} objects")


if __name__ == "__main__":
    main()
