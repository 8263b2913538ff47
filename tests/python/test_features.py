"""slowfeat.features: bit equality with `slowfeat features fit`, views without copies, errors,
and the GIL released during a fit."""

import os
import threading
import time
import unittest

import numpy as np

import slowfeat
from slowfeat import features
from support import DATA, ScratchTestCase, run_cli

X_PATH = os.path.join(DATA, "features", "x.npy")          # 900 x 24 float32, three trajectories
LENGTHS_PATH = os.path.join(DATA, "features", "lengths.npy")


class MatchesFitProgram(ScratchTestCase):
    def setUp(self):
        super().setUp()
        self.x = np.load(X_PATH)
        self.lengths = np.load(LENGTHS_PATH)

    def cli_fit(self, method, k, *extra):
        out = os.path.join(self.dir, method)
        run_cli("features", "fit", "--method", method, "--input", X_PATH, "--lengths", LENGTHS_PATH, "-k", k,
                "--out", out, *extra)
        return out

    def assertSameAsProgram(self, proj, out):
        self.assertBitsEqual(proj.mean, np.load(os.path.join(out, "mean.npy")), "mean")
        self.assertBitsEqual(proj.matrix, np.load(os.path.join(out, "matrix.npy")), "matrix")
        self.assertBitsEqual(proj.values, np.load(os.path.join(out, "values.npy")), "values")
        self.assertBitsEqual(proj.transform(self.x), np.load(os.path.join(out, "features.npy")), "features")
        saved = os.path.join(self.dir, "mine.sfb")
        proj.save(saved)
        with open(saved, "rb") as a, open(os.path.join(out, "projection.sfb"), "rb") as b:
            self.assertEqual(a.read(), b.read(), "projection file")

    def test_fit_sfa(self):
        proj = features.fit_sfa(self.x, 8, lengths=self.lengths)
        self.assertEqual((proj.method, proj.input_dim, proj.output_dim), ("sfa", 24, 8))
        self.assertEqual(proj.report["rank"], 23)
        self.assertTrue(np.all(np.diff(proj.values) >= 0), "slowest first")
        self.assertSameAsProgram(proj, self.cli_fit("sfa", 8))

    def test_fit_pca(self):
        proj = features.fit_pca(self.x, 6, lengths=self.lengths)
        self.assertTrue(np.all(np.diff(proj.values) <= 0), "largest variance first")
        self.assertSameAsProgram(proj, self.cli_fit("pca", 6))

    def test_incsfa_updates_in_batches(self):
        inc = features.IncSFA(24, 4, seed=3)
        self.assertEqual((inc.input_dim, inc.output_dim, inc.whitening_dim), (24, 4, 8))
        for _ in range(2):
            inc.update(self.x, lengths=self.lengths)
        self.assertEqual(inc.samples, 1800)
        self.assertEqual(inc.derivative_updates, 2 * (900 - 3))
        self.assertSameAsProgram(inc.projection(), self.cli_fit("incsfa", 4, "--epochs", 2, "--seed", 3))

    def test_incsfa_batches_continue_the_trajectory(self):
        whole = features.IncSFA(24, 4, seed=1)
        whole.update(self.x, lengths=self.lengths)
        pieces = features.IncSFA(24, 4, seed=1)
        start = 0
        for length in self.lengths:
            for chunk in np.array_split(np.arange(start, start + length), 4):
                pieces.update(self.x[chunk])
            pieces.end_trajectory()
            start += length
        self.assertBitsEqual(pieces.projection().matrix, whole.projection().matrix, "matrix")
        self.assertBitsEqual(pieces.deltas, whole.deltas, "deltas")

    def test_float64_input_is_rounded_like_the_program(self):
        a = features.fit_sfa(self.x.astype(np.float64), 8, lengths=self.lengths)
        b = features.fit_sfa(self.x, 8, lengths=self.lengths)
        self.assertBitsEqual(a.matrix, b.matrix, "matrix")

    def test_projection_file_round_trip(self):
        proj = features.Projection.load(os.path.join(self.cli_fit("sfa", 8), "projection.sfb"))
        self.assertEqual(proj.method, "sfa")
        self.assertIsNone(proj.report)
        self.assertBitsEqual(proj.matrix, features.fit_sfa(self.x, 8, lengths=self.lengths).matrix, "matrix")


class Views(unittest.TestCase):
    def test_projection_arrays_are_read_only_views_of_its_memory(self):
        x = np.load(X_PATH)
        proj = features.fit_pca(x, 4)
        self.assertTrue(np.shares_memory(proj.matrix, proj.matrix), "each access views the same memory")
        self.assertTrue(np.shares_memory(proj.mean, proj.mean))
        for a in (proj.mean, proj.matrix, proj.values):
            self.assertFalse(a.flags.writeable)
        with self.assertRaises(ValueError):
            proj.matrix[0, 0] = 1.0
        matrix, expected = proj.matrix, proj.matrix.copy()
        del proj
        self.assertTrue(np.array_equal(matrix, expected), "a view keeps the projection alive")


class BadArguments(unittest.TestCase):
    def setUp(self):
        self.x = np.load(X_PATH)
        self.lengths = np.load(LENGTHS_PATH)

    def test_errors_carry_the_cpp_message(self):
        with self.assertRaisesRegex(ValueError, "k exceeds the rank of the covariance"):
            features.fit_sfa(self.x, 24, lengths=self.lengths)
        with self.assertRaisesRegex(ValueError, "lengths sum to 899 but the input has 900 rows"):
            features.fit_sfa(self.x, 4, lengths=[300, 250, 349])
        with self.assertRaisesRegex(ValueError, "trajectory 1 has length 0"):
            features.fit_sfa(self.x, 4, lengths=[900, 0])
        with self.assertRaisesRegex(ValueError, "k = 25 must be between 1 and the input dimension 24"):
            features.fit_pca(self.x, 25)
        bad = self.x.copy()
        bad[7, 3] = np.nan
        with self.assertRaisesRegex(ValueError, "non-finite value at row 7, column 3"):
            features.fit_pca(bad, 4)
        with self.assertRaisesRegex(TypeError, "expected float32 or float64 values, got int64"):
            features.fit_pca(self.x.astype(np.int64), 4)
        with self.assertRaisesRegex(ValueError, "expected a non-empty 2-D array"):
            features.fit_pca(self.x[0], 4)
        with self.assertRaisesRegex(TypeError, "lengths must be integers"):
            features.fit_pca(self.x, 4, lengths=[450.0, 450.0])
        with self.assertRaisesRegex(ValueError, "X has 23 columns, the projection takes 24"):
            features.fit_pca(self.x, 4).transform(self.x[:, 1:])
        with self.assertRaisesRegex(RuntimeError, "no-such.sfb"):
            features.Projection.load("/nonexistent/no-such.sfb")

    def test_incsfa_refuses_bad_parameters_and_batches(self):
        with self.assertRaisesRegex(ValueError, "need 0 < k <= whitening_dim <= D"):
            features.IncSFA(4, 5)
        with self.assertRaisesRegex(ValueError, "need 0 < eta < 0.5"):
            features.IncSFA(24, 4, eta=0.7)
        inc = features.IncSFA(24, 4)
        inc.update(self.x[:10])
        bad = self.x[10:20].copy()
        bad[9, 0] = np.inf
        with self.assertRaisesRegex(ValueError, "non-finite value at row 9, column 0"):
            inc.update(bad)
        self.assertEqual(inc.samples, 10, "a bad batch changes nothing")
        with self.assertRaisesRegex(ValueError, "batch has 3 columns, input_dim is 24"):
            inc.update(self.x[:, :3])


class Gil(unittest.TestCase):
    def test_a_fit_lets_other_python_threads_run(self):
        rng = np.random.default_rng(0)
        x = rng.standard_normal((40000, 128)).astype(np.float32)
        span = {}

        def fit():
            span["start"] = time.perf_counter()
            features.fit_pca(x, 8)
            span["end"] = time.perf_counter()

        worker = threading.Thread(target=fit)
        ticks = []
        worker.start()
        while worker.is_alive():
            ticks.append(time.perf_counter())
        worker.join()
        # Ticks strictly inside the C++ call (a margin for entering and leaving it): with the GIL
        # held there would be none.
        margin = 0.2 * (span["end"] - span["start"])
        inside = [t for t in ticks if span["start"] + margin < t < span["end"] - margin]
        self.assertGreater(len(inside), 100, f"fit took {span['end'] - span['start']:.3f} s")


if __name__ == "__main__":
    unittest.main()
