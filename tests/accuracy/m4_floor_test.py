"""M4's floor at the defaults against the independent path tracer's 32 x 32 grid
(tests/data/reference/m4_floor_grid32.csv, 0.5% per cell; tests/reference/README.md), in the study's
report measure: RMS over the cells of each cell's worst channel, relative to the reference's maximum,
over the whole floor and over the ring of cells along the room's four walls, the concave contact
where constant leaves go wrong. Without the gather at the leaves (--leaf-gather off) the floor is at
1.02% and the ring at 2.30%; with it 0.55% and 0.77% (22 Dec)."""
import os
import sys

import numpy as np

from face_means import baked_reference_grid, grid_rms

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
FLOOR_BOUND, WALLS_BOUND = 0.008, 0.012


def main():
    cells, baked = baked_reference_grid(CLI, SOURCE, "tests/data/reference/m4_floor_grid32.csv")
    i, j = cells[:, 0], cells[:, 1]
    n = int(i.max()) + 1
    ring = (i == 0) | (i == n - 1) | (j == 0) | (j == n - 1)
    floor, walls = grid_rms(cells, baked), grid_rms(cells, baked, ring)
    print(f"M4 floor: RMS {100 * floor:.2f}% (bound {100 * FLOOR_BOUND:g}%), "
          f"along the walls {100 * walls:.2f}% (bound {100 * WALLS_BOUND:g}%)")
    failed = not (floor < FLOOR_BOUND and walls < WALLS_BOUND)
    print("failed" if failed else "passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
