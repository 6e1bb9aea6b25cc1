"""The closed cube lit from its top, baked at the defaults through the final gather, at seeds 0-3:
each face's mean of B(x) within 0.5% of the continuous face means of an independent collocation solve
(tests/reference/path_tracer_test.py's cube_face_means_by_collocation; furnace_test holds the same
values), and the light reflected, the sum over the six unit faces of B - E, within 2e-3 of
1 / (1/rho - 1) = 1. 24 Dec, seeds 0-7: worst face +0.15% (the bottom), energy 0.9992-1.0000. The
solve's own leaf values at the same settings stray up to 1.8% (furnace_test says why): what a user
gets is the gather's, and this checks it at every draw, not at the default one alone."""
import os
import sys

from face_means import baked_face_means

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
SCENE = os.path.join(SOURCE, "examples/cube_top_emitter/cube_top_emitter.obj")
CONTINUOUS = [1.10428, 0.17125] + [0.18112] * 4  # top, bottom, four sides
EMISSION = [1, 0, 0, 0, 0, 0]
FACE_BOUND = 5e-3
ENERGY_BOUND = 2e-3


def main():
    failed = False
    for seed in range(4):
        reflected = 0
        for index, (name, mean) in enumerate(baked_face_means(CLI, SCENE, "--seed", str(seed))):
            # Grey: the channels agree, so the red one stands for all three.
            error = mean[0] / CONTINUOUS[index] - 1
            reflected += mean[0] - EMISSION[index]
            ok = abs(error) < FACE_BOUND
            failed |= not ok
            print(f"seed {seed} face {index} ({name}): {mean[0]:.5f} against {CONTINUOUS[index]:.5f}: {100 * error:+.3f}%"
                  f"{'' if ok else '  FAILED'}")
        ok = abs(reflected - 1) < ENERGY_BOUND
        failed |= not ok
        print(f"seed {seed}: reflected {reflected:.5f} against 1{'' if ok else '  FAILED'}")
    print("failed" if failed else "passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
