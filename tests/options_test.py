"""Each option is defined once: README.md's option tables must say what `penumbra bake --help`,
`penumbra study --help`, `penumbra batch --help` and `penumbra bench-rays --help` say (names, defaults, meanings), and stats.json's
"settings" must hold every solver setting of the run under its option's name."""
import json
import os
import re
import subprocess
import sys
import tempfile
import unittest

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]

# bake's options that are not solver settings: they choose outputs.
OUTPUT_OPTIONS = {"--probe", "--vertex-colors", "--lightmaps", "--texel-density", "--lightmap-res", "--pov", "--camera",
                  "--exposure", "--progress"}
# In --help but not in the tables: the usage line above each table shows them.
USAGE_OPTIONS = {"--help", "--output"}

HELP_LINE = re.compile(r"^  (?P<names>-\S+)(?: (?P<type>[A-Z]+(?::[A-Z]+)?)(?:=(?P<default>\S+))?)?(?: REQUIRED)?(?: \.\.\.)?"
                       r"(?:\s+(?P<meaning>\S.*))?$")


def help_options(command):
    """--name: (default or None, meaning) from `penumbra COMMAND --help`."""
    r = subprocess.run([CLI, command, "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    lines = lines[lines.index("Options:") + 1:]
    options = {}
    for k, line in enumerate(lines):
        m = HELP_LINE.match(line)
        if not m:
            continue
        meaning = m["meaning"] if m["meaning"] is not None else lines[k + 1].strip()
        name = [n for n in m["names"].split(",") if n.startswith("--")][0]
        options[name] = (m["default"], meaning)
    return options


def readme_table(usage):
    """--name: (default cell, meaning cell) of the first options table after the line `usage`."""
    with open(os.path.join(SOURCE, "README.md"), encoding="utf-8") as f:
        lines = f.read().splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith(usage))
    start = next(k for k in range(start, len(lines)) if lines[k] == "| option | default | meaning |") + 2
    rows = {}
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        assert len(cells) == 3, line
        for name in re.findall(r"`(--[\w-]+)`", cells[0]):
            rows[name] = (cells[1], cells[2])
    return rows


def same_default(readme, shown):
    """README's backquoted default against the one --help shows: the same values, numbers by value."""
    ours, theirs = readme.strip("`").split(","), shown.strip("[]").split(",")
    if len(ours) != len(theirs):
        return False
    for a, b in zip(ours, theirs):
        try:
            if float(a) != float(b):
                return False
        except ValueError:
            if a != b:
                return False
    return True


def meminfo_mib(key):
    with open("/proc/meminfo") as f:
        for line in f:
            name, value = line.split(":")
            if name == key:
                return int(value.split()[0]) / 1024
    raise AssertionError(f"/proc/meminfo has no {key}")


class Options(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        commands = ["bake", "study", "batch", "bench-rays"]
        cls.help = {command: help_options(command) for command in commands}
        cls.readme = {command: readme_table(f"build/penumbra {command} ") for command in commands}

    def check_table(self, command):
        shown, documented = self.help[command], self.readme[command]
        self.assertEqual(set(documented), set(shown) - USAGE_OPTIONS, f"{command}: README's options against --help")
        for name, (default, meaning) in documented.items():
            help_default, help_meaning = shown[name]
            as_bake = self.help["bake"].get(name)
            if default == "as bake":
                self.assertEqual((help_default, help_meaning), as_bake, f"{command} {name} is documented as bake's")
            elif default.startswith("`"):
                self.assertIsNotNone(help_default, f"{command} {name}: --help shows no default")
                self.assertTrue(same_default(default, help_default), f"{command} {name}: README {default}, --help {help_default}")
            else:  # a description (off, none, framed): no value is the default
                self.assertIsNone(help_default, f"{command} {name}: README says {default}, --help shows {help_default}")
            if meaning.startswith("as bake's"):
                self.assertEqual(help_meaning, as_bake[1], f"{command} {name} is documented as bake's")
            else:
                self.assertEqual(meaning.replace("`", ""), help_meaning, f"{command} {name}")

    def test_bake_table_is_the_help(self):
        self.check_table("bake")

    def test_study_table_is_the_help(self):
        self.check_table("study")

    def test_batch_table_is_the_help(self):
        self.check_table("batch")

    def test_bench_rays_table_is_the_help(self):
        self.check_table("bench-rays")

    def test_stats_record_every_solver_setting(self):
        given = {"--oracle": "ceb", "--eps": "0.05", "--transport": "midpoint", "--reconstruction": "smooth",
                 "--gather-eps": "0.01", "--gather-rays": "4", "--max-links": "100000"}
        available_before, memory_total = meminfo_mib("MemAvailable"), meminfo_mib("MemTotal")
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "out")
            args = [a for pair in given.items() for a in pair]
            r = subprocess.run([CLI, "bake", os.path.join(SOURCE, "examples", "m1", "m1.obj"), "-o", out, "--progress", "plain", *args],
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(out, "stats.json")) as f:
                settings = json.load(f)["settings"]
        solver_options = set(self.help["bake"]) - OUTPUT_OPTIONS - USAGE_OPTIONS
        self.assertEqual({"--" + key for key in settings}, solver_options)
        # --memory-budget 0 (the default) is recorded as the MiB it resolved to: 75% of MemAvailable.
        budget = settings.pop("memory-budget")
        self.assertEqual(self.help["bake"]["--memory-budget"][0], "0")
        self.assertIsInstance(budget, int)
        self.assertGreater(budget, 0.75 * 0.5 * available_before)
        self.assertLessEqual(budget, 0.75 * memory_total)
        for key, value in settings.items():
            expected = given.get("--" + key, self.help["bake"]["--" + key][0])
            self.assertTrue(same_default(expected, str(value)), f"{key}: {value}, expected {expected}")


if __name__ == "__main__":
    sys.exit(unittest.main())
