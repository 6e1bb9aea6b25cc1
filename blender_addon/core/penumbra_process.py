"""Runs `penumbra bake` as a child process and follows its `--progress json` lines (README, "Progress")."""

import json
import math
import os
import queue
import shutil
import signal
import subprocess
import threading
from dataclasses import dataclass, field

EXECUTABLE_NAME = "penumbra"

# POV-Ray shows a baked radiosity B as B/pi x exposure, Blender shows an Emission of colour B as B:
# with exposure pi the POV-Ray picture looks like Blender's. glTF colours then hold B x pi.
DISPLAY_EXPOSURE = math.pi

EXIT_MEANINGS = {
    1: "internal error in Penumbra",
    2: "Penumbra rejected an option",
    3: "Penumbra could not read the exported scene",
    4: "nothing to bake",
    5: "Penumbra could not write its results",
    130: "the bake was cancelled",
}


class PenumbraError(Exception):
    """A failure to report to the user as it is."""


def find_executable(configured, addon_directory):
    """The configured executable, else `penumbra` on PATH, else the one beside the add-on."""
    if configured:
        path = os.path.abspath(os.path.expanduser(configured))
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            raise PenumbraError(f"The Penumbra executable set in the add-on's preferences, {path}, "
                                f"does not exist or is not executable")
        return path
    on_path = shutil.which(EXECUTABLE_NAME)
    if on_path:
        return on_path
    beside = os.path.join(addon_directory, EXECUTABLE_NAME)
    if os.path.isfile(beside) and os.access(beside, os.X_OK):
        return beside
    raise PenumbraError(f"No Penumbra executable: none on PATH nor at {beside}; set its path in "
                        f"Preferences > Add-ons > Penumbra")


@dataclass
class BakeOptions:
    oracle: str = "tebw"
    eps: float = 0.004
    T: float = 45.0
    weighted_links: str = "emitters"  # the penumbra weight on the lamps' links alone; "all": every link (--weighted-links)
    samples: int = 16
    vertex_colors: bool = True
    lightmaps: bool = False
    lightmap_resolution: int = 512
    threads: int = 0


def bake_command(executable, obj_path, output_directory, options):
    command = [executable, "bake", obj_path, "-o", output_directory, "--progress", "json",
               "--oracle", options.oracle, "--eps", repr(options.eps), "--T", repr(options.T),
               "--weighted-links", options.weighted_links, "--samples", str(options.samples),
               "--threads", str(options.threads), "--exposure", repr(DISPLAY_EXPOSURE), "--pov"]
    if options.vertex_colors:
        command.append("--vertex-colors")
    if options.lightmaps:
        command += ["--lightmaps", "--lightmap-res", str(options.lightmap_resolution)]
    return command


@dataclass
class Progress:
    """What the JSON lines have said so far."""
    phase: str = "starting"
    fraction: float = 0.0
    eta: float = -1.0
    warnings: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    error: str = ""
    exit_code: int = None
    finished: bool = False
    other_output: list = field(default_factory=list)  # lines that were not JSON (a crash's message)

    def read(self, line):
        line = line.strip()
        if not line:
            return
        try:
            event = json.loads(line)
        except ValueError:
            self.other_output.append(line)
            return
        kind = event.get("event")
        if kind in ("phase", "progress"):
            self.phase = event.get("phase", self.phase)
            self.fraction = float(event.get("fraction", 0.0)) if kind == "progress" else 0.0
            self.eta = float(event.get("eta", -1.0)) if kind == "progress" else -1.0
        elif kind == "warning":
            self.warnings.append(event.get("message", ""))
        elif kind == "note":
            self.notes.append(event.get("message", ""))
        elif kind == "error":
            self.error = event.get("message", "")
            self.exit_code = event.get("exit_code")
        elif kind == "done":
            self.finished = True

    def status(self):
        text = f"{self.phase} {100 * self.fraction:.0f}%"
        return text + (f", {self.eta:.0f} s left" if self.eta >= 0 else "")


class PenumbraProcess:
    """The child process; a thread moves its stderr lines into a queue so that polls never block."""

    def __init__(self, command):
        try:
            self._process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                             stderr=subprocess.PIPE, text=True, errors="replace")
        except OSError as error:
            raise PenumbraError(f"Cannot start {command[0]}: {error.strerror}")
        self.progress = Progress()
        self._lines = queue.Queue()
        self._reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._reader.start()

    def _read_stderr(self):
        for line in self._process.stderr:
            self._lines.put(line)
        self._process.stderr.close()

    def _drain(self):
        while True:
            try:
                self.progress.read(self._lines.get_nowait())
            except queue.Empty:
                return

    def poll(self):
        """Reads what has arrived; returns the exit code once the process and its output have ended."""
        self._drain()
        if self._process.poll() is None or self._reader.is_alive():
            return None
        self._drain()
        return self._process.returncode

    def wait(self):
        self._process.wait()
        self._reader.join()
        self._drain()
        return self._process.returncode

    def cancel(self):
        """Asks Penumbra to stop (it writes nothing then) and waits for it; kills it if it lingers."""
        if self._process.poll() is None:
            self._process.send_signal(signal.SIGINT)
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
        return self.wait()

    def failure(self, exit_code):
        """The message for a non-zero exit code."""
        meaning = EXIT_MEANINGS.get(exit_code, f"Penumbra exited with status {exit_code}")
        detail = self.progress.error or " ".join(self.progress.other_output[-3:])
        return f"{meaning}: {detail}" if detail else meaning
