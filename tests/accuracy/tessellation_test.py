"""The same surface, tessellated otherwise, bakes the same light: the empty Cornell box
(tests/data/scenes/cornell_empty.obj) as it is, and with its back wall, a quad, given as two
triangles. Every face's mean (face_means.py, stratified points) must agree between the two within
BOUND per channel, the back wall's as the area-weighted mean of its triangles. Until 22 Dec the
gather at the leaves read a triangle leaf at the midpoint of an edge (Element::point(0.5, 0.5)),
not at its centre: the ceiling beside the triangles' back wall came out 1.5-2.2% darker than beside
the quad's. With the fix alone 0.4-0.6% was left on the ceiling, which sees the top of the back wall
most while the gather took each source at its mean radiosity, which depends on how the wall is
divided; near sources taken part by part (FinalGather::source_light) leave 0.3%."""
import os
import sys
import tempfile

import numpy as np

from face_means import baked_face_means, read_faces, within

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
SCENE = os.path.join(SOURCE, "tests/data/scenes/cornell_empty.obj")
BOUND = 0.005


def triangulated_back_wall(work):
    """A copy of the scene (beside its MTL) whose back wall's quad f a b c d is f a b c and f a c d."""
    lines, split = [], False
    current = None
    for line in open(SCENE):
        words = line.split()
        if words and words[0] == "o":
            current = words[1]
        if current == "back_wall" and words and words[0] == "f" and len(words) == 5:
            a, b, c, d = words[1:]
            lines += [f"f {a} {b} {c}\n", f"f {a} {c} {d}\n"]
            split = True
            continue
        lines.append(line.replace("mtllib cornell_empty.mtl", "mtllib " + os.path.join(os.path.dirname(SCENE), "cornell_empty.mtl")))
    assert split, "the back wall is no longer one quad"
    path = os.path.join(work, "cornell_empty_triangles.obj")
    with open(path, "w") as f:
        f.writelines(lines)
    return path


def area(corners):
    return 0.5 * np.linalg.norm(sum(np.cross(corners[i], corners[(i + 1) % len(corners)]) for i in range(len(corners))))


def main():
    with tempfile.TemporaryDirectory() as work:
        triangles = triangulated_back_wall(work)
        quad_means = baked_face_means(CLI, SCENE)
        triangle_means = baked_face_means(CLI, triangles)
        vertices, faces = read_faces(triangles)
    wall = [k for k, (name, _) in enumerate(faces) if name == "back_wall"]
    areas = np.array([area(vertices[faces[k][1]]) for k in wall])
    merged = sum(a * triangle_means[k][1] for a, k in zip(areas, wall)) / areas.sum()
    others = [m for k, (name, m) in enumerate(triangle_means) if k not in wall[1:]]
    others[wall[0]] = merged
    failed = False
    for (name, quad), triangle in zip(quad_means, others):
        failed |= not within(f"{name}, as triangles against as a quad", triangle, quad, BOUND)
    print("failed" if failed else "passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
