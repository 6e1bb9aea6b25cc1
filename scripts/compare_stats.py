#!/usr/bin/python3
"""Do two builds of penumbra bake the same scenes to the same results?

    scripts/compare_stats.py OLD_PENUMBRA NEW_PENUMBRA SCENE.obj... [-- OPTIONS [-- NEW_ONLY_OPTIONS]]

bakes every scene with both executables (each into its own temporary folder, with OPTIONS; the new
one also with NEW_ONLY_OPTIONS, for options the old one lacks) and compares their stats.json: the
link count and every object's mean radiosity must be identical to the bit. Prints what differs.
Exit status: 0 identical, 1 a difference, 2 a bad command line or a failed bake.
"""
import json
import os
import subprocess
import sys
import tempfile


def split_arguments(argv):
    """(old, new, scenes, options, new_only_options) from the command line."""
    head, _, tail = _partition(argv)
    if len(head) < 3:
        raise ValueError("need OLD_PENUMBRA NEW_PENUMBRA and at least one SCENE.obj")
    options, _, new_only = _partition(tail)
    return head[0], head[1], head[2:], options, new_only


def _partition(words):
    """The words before the first '--', whether there was one, the words after it."""
    if "--" not in words:
        return words, False, []
    k = words.index("--")
    return words[:k], True, words[k + 1:]


def bake(executable, scene, options, out):
    """stats.json of one bake; raises RuntimeError with the bake's last words when it fails."""
    r = subprocess.run([executable, "bake", scene, "-o", out, "--progress", "plain", *options], capture_output=True, text=True)
    if r.returncode != 0:
        last = r.stderr.strip().splitlines()[-1:] or ["(no message)"]
        raise RuntimeError(f"{executable} bake {scene} failed with exit code {r.returncode}: {last[0]}")
    with open(os.path.join(out, "stats.json")) as f:
        return json.load(f)


def bits(values):
    """A list of floats as their exact binary values."""
    return [float(v).hex() for v in values]


def differences(old, new):
    """What differs between two stats.json documents, one line each."""
    found = []
    if old["links"] != new["links"]:
        found.append(f"links: {old['links']} -> {new['links']}")
    old_objects = [o["name"] for o in old["objects"]]
    new_objects = [o["name"] for o in new["objects"]]
    if old_objects != new_objects:
        return found + [f"objects: {old_objects} -> {new_objects}"]
    for a, b in zip(old["objects"], new["objects"]):
        if bits(a["mean_radiosity"]) != bits(b["mean_radiosity"]):
            found.append(f"{a['name']} mean radiosity: {a['mean_radiosity']} -> {b['mean_radiosity']}")
    return found


def main(argv):
    try:
        old, new, scenes, options, new_only = split_arguments(argv)
    except ValueError as e:
        print(f"compare_stats: {e}\n{__doc__}", file=sys.stderr)
        return 2
    different = False
    with tempfile.TemporaryDirectory() as work:
        for k, scene in enumerate(scenes):
            try:
                a = bake(old, scene, options, os.path.join(work, f"old-{k}"))
                b = bake(new, scene, options + new_only, os.path.join(work, f"new-{k}"))
            except RuntimeError as e:
                print(f"compare_stats: {e}", file=sys.stderr)
                return 2
            found = differences(a, b)
            if found:
                different = True
                print(f"{scene}: DIFFERENT")
                for line in found:
                    print(f"  {line}")
            else:
                print(f"{scene}: identical ({a['links']} links, {len(a['objects'])} objects)")
    return 1 if different else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
