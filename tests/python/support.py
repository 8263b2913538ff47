"""Shared by the Python tests: where things are (set by tests/python/CMakeLists.txt), running
the `slowfeat` program, and a scratch directory per test."""

import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

SOURCE_DIR = os.environ["SLOWFEAT_SOURCE_DIR"]
CLI = os.environ["SLOWFEAT_CLI"]
SCRATCH = os.environ["SLOWFEAT_TEST_SCRATCH"]
DATA = os.path.join(SOURCE_DIR, "tests", "data")


def run_cli(*args):
    """Runs `slowfeat ARGS...`; fails the test with its output if it exits non-zero."""
    done = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if done.returncode != 0:
        raise AssertionError(f"slowfeat {' '.join(map(str, args))} exited {done.returncode}:\n{done.stderr}")
    return done.stdout


class ScratchTestCase(unittest.TestCase):
    """self.dir: an empty directory for this test, removed afterwards."""

    def setUp(self):
        os.makedirs(SCRATCH, exist_ok=True)
        self.dir = tempfile.mkdtemp(prefix=self.id().rsplit(".", 1)[-1] + "-", dir=SCRATCH)

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def assertBitsEqual(self, actual, expected, what):
        actual, expected = np.asarray(actual), np.asarray(expected)
        self.assertEqual(actual.shape, expected.shape, what)
        self.assertEqual(actual.dtype, expected.dtype, what)
        # Byte comparison: NaN == NaN and -0.0 != 0.0, as bit equality means.
        self.assertTrue(actual.tobytes() == expected.tobytes(), f"{what}: not bit-identical")
