"""slowfeat.QNetwork: PyTorch-trained weights, bit equality with `slowfeat net forward`, errors."""

import os
import unittest

import numpy as np

import slowfeat
from support import DATA, ScratchTestCase, run_cli

COMPACT = os.path.join(DATA, "cnn", "compact")
COMPACT_K5 = os.path.join(DATA, "cnn", "compact_k5")


def rel_err(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


class MatchesForwardProgram(ScratchTestCase):
    def cli_forward(self, weights, frames_path, *extra):
        q_path = os.path.join(self.dir, "q.npy")
        h_path = os.path.join(self.dir, "h.npy")
        run_cli("net", "forward", "--weights", weights, "--frames", frames_path, "--out", q_path, "--hidden", h_path,
                *extra)
        return np.load(q_path), np.load(h_path)

    def test_state_dict_weights_from_pytorch(self):
        net = slowfeat.QNetwork.load(os.path.join(COMPACT, "weights"))
        self.assertEqual(net.shape["hidden"], 64)
        self.assertEqual((net.num_actions, net.extra_features, net.param_count), (9, 0, 69897))
        frames_path = os.path.join(COMPACT, "frames.npy")
        frames = np.load(frames_path)
        q, hidden = net.forward(frames)
        self.assertEqual((q.shape, q.dtype, hidden.shape), ((8, 9), np.float32, (8, 64)))
        cli_q, cli_h = self.cli_forward(os.path.join(COMPACT, "weights"), frames_path)
        self.assertBitsEqual(q, cli_q, "q")
        self.assertBitsEqual(hidden, cli_h, "hidden")
        # ... and the PyTorch reference the weights came with.
        self.assertLess(rel_err(q, np.load(os.path.join(COMPACT, "q.npy"))), 1e-4)
        self.assertLess(rel_err(hidden, np.load(os.path.join(COMPACT, "hidden.npy"))), 1e-4)
        for name, tensor in net.state_dict().items():
            self.assertBitsEqual(tensor, np.load(os.path.join(COMPACT, "weights", name + ".npy")), name)

    def test_network_with_external_features(self):
        weights = os.path.join(self.dir, "k5")
        run_cli("net", "init", "--config", "compact", "--extra", 5, "--seed", 1234, "--out", weights)
        net = slowfeat.QNetwork.load(weights)
        frames_path, extra_path = os.path.join(COMPACT_K5, "frames.npy"), os.path.join(COMPACT_K5, "extra.npy")
        q, hidden = net.forward(np.load(frames_path), np.load(extra_path))
        cli_q, cli_h = self.cli_forward(weights, frames_path, "--features", extra_path)
        self.assertBitsEqual(q, cli_q, "q")
        self.assertBitsEqual(hidden, cli_h, "hidden")
        self.assertLess(rel_err(q, np.load(os.path.join(COMPACT_K5, "q.npy"))), 1e-4)

    def test_one_frame_and_strided_frames(self):
        net = slowfeat.QNetwork.load(os.path.join(COMPACT, "weights"))
        frames = np.load(os.path.join(COMPACT, "frames.npy"))
        q_all, _ = net.forward(frames)
        q_one, h_one = net.forward(frames[3])
        self.assertEqual((q_one.shape, h_one.shape), ((9,), (64,)))
        np.testing.assert_allclose(q_one, q_all[3], rtol=1e-5, atol=1e-6)
        reversed_frames = frames[::-1]
        self.assertFalse(reversed_frames.flags.c_contiguous)
        self.assertBitsEqual(net.forward(reversed_frames)[0], net.forward(np.ascontiguousarray(reversed_frames))[0], "q")

    def test_forward_leaves_the_callers_denormals_alone(self):
        net = slowfeat.QNetwork.load(os.path.join(COMPACT, "weights"))
        net.forward(np.load(os.path.join(COMPACT, "frames.npy")))
        tiny = np.float32(1e-38) * np.float32(1e-3)  # a float32 denormal unless flushed to zero
        self.assertGreater(tiny, 0.0)


class BadArguments(unittest.TestCase):
    def test_errors_carry_the_cpp_message(self):
        net = slowfeat.QNetwork.load(os.path.join(COMPACT, "weights"))
        frames = np.load(os.path.join(COMPACT, "frames.npy"))
        with self.assertRaisesRegex(TypeError, "frames must be uint8 pixels, got float32"):
            net.forward(frames.astype(np.float32))
        with self.assertRaisesRegex(ValueError, r"frames must be \(N, 64, 64, 3\)"):
            net.forward(frames[:, :32])
        with self.assertRaisesRegex(ValueError, "takes no external features"):
            net.forward(frames, np.zeros((8, 5), np.float32))
        with self.assertRaisesRegex(RuntimeError, "no-such-dir"):
            slowfeat.QNetwork.load("/nonexistent/no-such-dir")

    def test_features_are_required_by_a_network_that_takes_them(self):
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            run_cli("net", "init", "--config", "compact", "--extra", 5, "--out", d)
            net = slowfeat.QNetwork.load(d)
        frames = np.load(os.path.join(COMPACT_K5, "frames.npy"))
        with self.assertRaisesRegex(ValueError, "takes 5 external features"):
            net.forward(frames)
        with self.assertRaisesRegex(ValueError, r"features must be \(8, 5\)"):
            net.forward(frames, np.zeros((8, 4), np.float32))


if __name__ == "__main__":
    unittest.main()
