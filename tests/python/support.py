"""What the Python tests share: where the sources and the CLI are (ctest sets SWIRL_SOURCE_DIR, SWIRL_BINARY
and PYTHONPATH to the module's build folder, tests/CMakeLists.txt), running the CLI, reading its PLY frames,
and the FNV-1a 64 checksum of fluid/checksum.h."""

import atexit
import os
import shutil
import subprocess
import tempfile

import numpy as np

SOURCE_DIR = os.environ.get("SWIRL_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SWIRL = os.environ.get("SWIRL_BINARY", os.path.join(SOURCE_DIR, "build", "swirl"))


def source(relative):
    return os.path.join(SOURCE_DIR, relative)


def run_cli(*args):
    """Runs the swirl CLI; returns (exit code, stderr text)."""
    r = subprocess.run([SWIRL, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return r.returncode, r.stderr


def cli_error(*args):
    """The message the CLI prints after "error: " (its last such line), or None."""
    _, err = run_cli(*args)
    lines = [l[len("error: "):] for l in err.splitlines() if l.startswith("error: ")]
    return lines[-1] if lines else None


def scratch(name):
    """A fresh directory of its own for one test, removed when the test process ends."""
    path = tempfile.mkdtemp(prefix="swirl_py_" + name + "_")
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    return path


def read_ply(path):
    """The float columns of a binary little-endian PLY frame written by swirl, by name."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    names, count = [], 0
    for line in data[:end].decode("ascii").splitlines():
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            count = int(words[2])
        elif words[:2] == ["property", "float"]:
            names.append(words[2])
    table = np.frombuffer(data, dtype=np.dtype([(n, "<f4") for n in names]), count=count, offset=end)
    return {n: table[n] for n in names}


FNV_OFFSET = 1469598103934665603
FNV_PRIME = 1099511628211


def fnv1a(data, h=FNV_OFFSET):
    for b in data:
        h = ((h ^ b) * FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return h


def frame_checksum(path):
    """stateChecksum (fluid/checksum.h) of the state a float PLY frame holds: x then v, in store order."""
    c = read_ply(path)
    x = np.stack([c["x"], c["y"], c["z"]], axis=1).astype("<f4")
    v = np.stack([c["vx"], c["vy"], c["vz"]], axis=1).astype("<f4")
    return fnv1a(v.tobytes(), fnv1a(x.tobytes()))
