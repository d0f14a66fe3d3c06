"""Helpers shared by the Python end-to-end tests: where the tools and the sample images are,
running a tool, and a per-test scratch folder. Each test file puts tests/common on sys.path."""
import os
import subprocess
import tempfile
import unittest

BIN = os.environ.get("SPLINETREE_BIN", "build/bin")
DATA = "/usr/lib/python3/dist-packages/skimage/data"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def tool(name, *args, check=True, stdin=None):
    """Runs `splinetree-NAME ARGS` (name None: the front command) and returns the CompletedProcess
    (bytes output); with check, a non-zero exit fails the test with the tool's stderr."""
    exe = "splinetree" if name is None else "splinetree-" + name
    result = subprocess.run([os.path.join(BIN, exe), *map(str, args)], capture_output=True, input=stdin)
    if check and result.returncode != 0:
        raise AssertionError(f"{exe} {' '.join(map(str, args))} failed ({result.returncode}): {result.stderr.decode()}")
    return result


def st(*args, check=True, stdin=None):
    """Runs `splinetree ARGS` through the front command."""
    return tool(None, *args, check=check, stdin=stdin)


class Workdir(unittest.TestCase):
    """A test with a scratch folder, removed afterwards."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, *parts):
        return os.path.join(self.dir, *parts)
