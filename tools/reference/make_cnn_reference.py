#!/usr/bin/python3
"""Golden data for the Q-network (tests/nn/cnn_golden_test.cpp): PyTorch builds the same
network with the same weights, runs a batch, the Huber loss on the taken actions, the
gradients, and three Adam steps with gradient-norm clipping, and writes everything as .npy
under tests/data/cnn/<config>/. Run with Debian's python3-torch:

    /usr/bin/python3 tools/reference/make_cnn_reference.py

Weights are not random torch draws: they come from slowfeat's Pcg32 (reimplemented below,
bit-exact), drawn as sf::nn::cnn_init_params does, so the C++ test can regenerate the paper
network's 2.1 M weights instead of committing 8.5 MB. The compact configuration's weights are
also written as one .npy per state_dict tensor (the import format of `slowfeat net`).
For the paper network, the 2 M-element fc1 weight ("7.weight") gradient and updated values
are stored for every 97th element only (flat index i*97), to keep the data small.
"""
import os
import sys

import numpy as np
import torch
import torch.nn as tnn

MASK64 = (1 << 64) - 1


class Pcg32:
    """O'Neill's PCG-XSH-RR 64/32, identical to sf::Pcg32."""

    def __init__(self, seed=0x853C49E6748FEA9B, stream=0xDA3E39CB94B95BDB):
        self.state = 0
        self.inc = ((stream << 1) | 1) & MASK64
        self.next_u32()
        self.state = (self.state + seed) & MASK64
        self.next_u32()

    def next_u32(self):
        old = self.state
        self.state = (old * 6364136223846793005 + self.inc) & MASK64
        xorshifted = (((old >> 18) ^ old) >> 27) & 0xFFFFFFFF
        rot = old >> 59
        return ((xorshifted >> rot) | (xorshifted << ((32 - rot) & 31))) & 0xFFFFFFFF

    def u32_array(self, n):
        return np.array([self.next_u32() for _ in range(n)], dtype=np.uint64)


# Seeds shared with the C++ tests and the firmware self-test (firmware_core/selftest/nn_checks.cpp).
WEIGHT_SEED = 1234
FRAME_SEED = 99

CONFIGS = {
    # name: (c1, c2, c3, hidden, extra, actions, batch)
    "paper": (16, 32, 64, 512, 0, 9, 4),
    "compact": (8, 16, 16, 64, 0, 9, 8),
    "compact_k5": (8, 16, 16, 64, 5, 9, 8),
}
FC1_STRIDE = 97
# Huber gradients are bounded by 1/batch per sample, so the SPEC's clip norm of 10 never acts
# on this data; the reference clips at 0.25 so that the clipping path is exercised.
CLIP_NORM = 0.25


def pcg_weights(shape_list, rng):
    """Tensors in state_dict order, each value (2u - 1) * (1/sqrt(fan_in)) in float32."""
    out = []
    for shape, fan_in in shape_list:
        n = int(np.prod(shape))
        u = (rng.u32_array(n) >> np.uint64(8)).astype(np.float32) * np.float32(1.0 / 16777216.0)
        bound = np.float32(1.0) / np.sqrt(np.float32(fan_in))
        centred = np.float32(2.0) * u - np.float32(1.0)
        out.append((centred * bound).astype(np.float32).reshape(shape))
    return out


class QNet(tnn.Module):
    """The paper's CNN; with extra > 0 the k features join the hidden layer before the head."""

    def __init__(self, c1, c2, c3, hidden, extra, actions):
        super().__init__()
        self.body = tnn.Sequential(
            tnn.Conv2d(3, c1, 3, 2, 1), tnn.ReLU(), tnn.Conv2d(c1, c2, 3, 2, 1), tnn.ReLU(),
            tnn.Conv2d(c2, c3, 3, 2, 1), tnn.ReLU(), tnn.Flatten(), tnn.Linear(c3 * 64, hidden), tnn.ReLU())
        self.head = tnn.Linear(hidden + extra, actions)

    def forward(self, x, extra=None):
        h = self.body(x)
        z = h if extra is None else torch.cat([h, extra], dim=1)
        return self.head(z), h

    def named_tensors(self):
        # state_dict names of the equivalent nn.Sequential (head = index 9).
        b = self.body
        return [("0.weight", b[0].weight), ("0.bias", b[0].bias), ("2.weight", b[2].weight), ("2.bias", b[2].bias),
                ("4.weight", b[4].weight), ("4.bias", b[4].bias), ("7.weight", b[7].weight), ("7.bias", b[7].bias),
                ("9.weight", self.head.weight), ("9.bias", self.head.bias)]


def save(path, array):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    np.save(path, np.ascontiguousarray(array))


def write_tensors(directory, net, which, sample_fc1):
    for name, p in net.named_tensors():
        t = (p.grad if which == "grad" else p).detach().numpy().astype(np.float32)
        if sample_fc1 and name == "7.weight":
            save(os.path.join(directory, name + ".sampled.npy"), t.reshape(-1)[::FC1_STRIDE])
        else:
            save(os.path.join(directory, name + ".npy"), t)


def make(name, root):
    c1, c2, c3, hidden, extra, actions, batch = CONFIGS[name]
    torch.manual_seed(0)
    net = QNet(c1, c2, c3, hidden, extra, actions)
    fans = [27, 27, c1 * 9, c1 * 9, c2 * 9, c2 * 9, c3 * 64, c3 * 64, hidden + extra, hidden + extra]
    tensors = net.named_tensors()
    values = pcg_weights([(tuple(p.shape), f) for (_, p), f in zip(tensors, fans)], Pcg32(WEIGHT_SEED))
    with torch.no_grad():
        for (_, p), v in zip(tensors, values):
            p.copy_(torch.from_numpy(v))
    out = os.path.join(root, name)
    if name == "compact":
        for (tname, _), v in zip(tensors, values):
            save(os.path.join(out, "weights", tname + ".npy"), v)

    frames = (Pcg32(FRAME_SEED).u32_array(batch * 64 * 64 * 3) >> np.uint64(24)).astype(np.uint8)
    frames = frames.reshape(batch, 64, 64, 3)
    gen = np.random.default_rng(7)
    actions_taken = (np.arange(batch) % actions).astype(np.int32)
    targets = (gen.normal(size=batch) * 3.0).astype(np.float32)  # some |error| > 1: both Huber branches
    feats = gen.normal(size=(batch, extra)).astype(np.float32) if extra else None
    save(os.path.join(out, "frames.npy"), frames)
    save(os.path.join(out, "actions.npy"), actions_taken)
    save(os.path.join(out, "targets.npy"), targets)
    if extra:
        save(os.path.join(out, "extra.npy"), feats)

    x = torch.from_numpy(frames.astype(np.float32) / np.float32(255.0)).permute(0, 3, 1, 2).contiguous()
    a = torch.from_numpy(actions_taken.astype(np.int64))
    y = torch.from_numpy(targets)
    f = torch.from_numpy(feats) if extra else None

    def loss_fn():
        q, h = net(x, f)
        return tnn.functional.smooth_l1_loss(q.gather(1, a[:, None])[:, 0], y), q, h

    loss, q, h = loss_fn()
    net.zero_grad()
    loss.backward()
    norm = torch.sqrt(sum((p.grad.double() ** 2).sum() for _, p in tensors)).item()
    save(os.path.join(out, "q.npy"), q.detach().numpy())
    save(os.path.join(out, "hidden.npy"), h.detach().numpy())
    save(os.path.join(out, "loss.npy"), np.array([loss.item()], dtype=np.float32))
    save(os.path.join(out, "grad_norm.npy"), np.array([norm], dtype=np.float32))
    write_tensors(os.path.join(out, "grads"), net, "grad", name == "paper")

    opt = torch.optim.Adam(net.parameters(), lr=1e-3, betas=(0.9, 0.999), eps=1e-8)
    for _ in range(3):
        opt.zero_grad()
        loss, _, _ = loss_fn()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), CLIP_NORM)
        opt.step()
    write_tensors(os.path.join(out, "after_adam3"), net, "param", name == "paper")
    if name == "compact":
        write_selftest_header(q.detach().numpy()[0], h.detach().numpy()[0])
    print(f"{name}: loss {loss.item():.6g}, first grad norm {norm:.6g} (clip at {CLIP_NORM}), batch {batch}")


SELFTEST_HEADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "firmware_core", "selftest",
                               "nn_reference_compact.h")


def write_selftest_header(q0, h0):
    """PyTorch's outputs for frame 0 of the compact golden batch, for the firmware self-test."""
    def floats(v):
        return ",\n    ".join(", ".join(float(x).hex() + "f" for x in v[i:i + 4]) for i in range(0, len(v), 4))
    text = f"""// Generated by tools/reference/make_cnn_reference.py: do not edit.
// PyTorch's Q-values and hidden layer for frame 0 of tests/data/cnn/compact (compact CNN,
// weights from Pcg32({WEIGHT_SEED}), frame bytes = Pcg32({FRAME_SEED}).next_u32() >> 24 in HWC order).
#pragma once

namespace sf {{
namespace selftest {{

constexpr unsigned kNnRefWeightSeed = {WEIGHT_SEED}u;
constexpr unsigned kNnRefFrameSeed = {FRAME_SEED}u;
constexpr float kNnRefQ[{len(q0)}] = {{
    {floats(q0)}}};
constexpr float kNnRefHidden[{len(h0)}] = {{
    {floats(h0)}}};

}}  // namespace selftest
}}  // namespace sf
"""
    with open(SELFTEST_HEADER, "w") as f:
        f.write(text)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data", "cnn")
    torch.set_num_threads(1)
    for name in CONFIGS:
        make(name, os.path.abspath(root))


if __name__ == "__main__":
    main()
