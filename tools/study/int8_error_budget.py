#!/usr/bin/python3
"""Where the int8 policy's greedy-action disagreement with float comes from (docs/int8.md,
"Error budget"): the float network run with simulated (fake) quantisation of chosen tensors,
its greedy actions against the float network's on frames recorded apart from the calibration.

  PYTHONPATH=build/host/python /usr/bin/python3 tools/study/int8_error_budget.py MODEL \
      CALIB_FRAMES EVAL_FRAMES [--variants NAME,NAME,...]

MODEL: a cnn-model blob or checkpoint (`slowfeat.QNetwork.load`); the frames: `slowfeat quant
record` output (N x 64 x 64 x 3 uint8). The simulation follows the shipped scheme (model.h,
quantize.h): weights symmetric per output channel, rounded half away from zero; ReLU outputs
asymmetric over [0, max] of the calibration frames (zero point at the bottom of the grid);
the frame exact (p / 255); the head's output exact (int32 accumulators). Biases and
requantisation are not rounded: the simulation isolates the tensor grids. "Per-channel"
activation scales are folded into the next layer's weights before those are quantised per
output channel, which is how an integer kernel could consume them (one multiplier per output,
integer inputs). Variants:

  shipped            int8 weights and activations, per-tensor activation scales
  weights-only       int8 weights, float activations
  activations-only   float weights, int8 activations
  head-input-int16   the hidden layer (the head's input) on a 16-bit grid, the rest as shipped
  all-int16-acts     every activation on a 16-bit grid, int8 weights
  per-channel-acts   per-channel scales for every activation tensor
  per-channel-hidden per-channel scales for the hidden layer only
  head-float         the head's weights float32 (reading the int8 hidden layer)
  only-<layer>-w     int8 weights of one layer (conv1, conv2, conv3, fc1, head), the rest float

The real integer path's agreement (`slowfeat quant compare`) is within a few tenths of a point
of the `shipped` row (97.90 against 98.14 % on the shipped source, docs/int8.md).
"""
import argparse
import sys

import numpy as np

LAYERS = ["conv1", "conv2", "conv3", "fc1", "head"]
PREFIX = ["0", "2", "4", "7", "9"]


def round_away(x):
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def conv3x3_s2(x, w, b):
    """x N,C,H,W; w O,C,3,3; stride 2, pad 1 (cnn_shape.h)."""
    n, c, h, _ = x.shape
    ho = h // 2
    xp = np.pad(x, ((0, 0), (0, 0), (1, 1), (1, 1)))
    cols = np.empty((n, ho, ho, c, 3, 3), x.dtype)
    for i in range(3):
        for j in range(3):
            cols[..., i, j] = xp[:, :, i:i + 2 * ho:2, j:j + 2 * ho:2].transpose(0, 2, 3, 1)
    y = cols.reshape(n * ho * ho, -1) @ w.reshape(w.shape[0], -1).T + b
    return y.reshape(n, ho, ho, -1).transpose(0, 3, 1, 2)


def quantize_weights(w, bits):
    rows = w.reshape(w.shape[0], -1)
    s = np.abs(rows).max(1) / (2 ** (bits - 1) - 1)
    s[s == 0] = 1.0
    return (round_away(rows / s[:, None]) * s[:, None]).reshape(w.shape)


def channel_axes(x):
    return (0, 2, 3) if x.ndim == 4 else (0,)


def act_scale(x, bits, per_channel):
    hi = x.max(axis=channel_axes(x)) if per_channel else np.asarray(x.max())
    return np.maximum(hi, 1e-30) / (2 ** bits - 1)


def fake_quant(x, scale, bits):
    s = scale.reshape((1, -1, 1, 1) if x.ndim == 4 else (1, -1)) if scale.ndim else scale
    return np.clip(round_away(x / s), 0, 2 ** bits - 1) * s


class Variant:
    def __init__(self, wbits=(8,) * 5, abits=(8,) * 4, per_channel=(False,) * 4):
        self.wbits, self.abits, self.per_channel = wbits, abits, per_channel


VARIANTS = {
    "shipped": Variant(),
    "weights-only": Variant(abits=(0,) * 4),
    "activations-only": Variant(wbits=(0,) * 5),
    "head-input-int16": Variant(abits=(8, 8, 8, 16)),
    "all-int16-acts": Variant(abits=(16,) * 4),
    "per-channel-acts": Variant(per_channel=(True,) * 4),
    "per-channel-hidden": Variant(per_channel=(False, False, False, True)),
    "head-float": Variant(wbits=(8, 8, 8, 8, 0)),
}
for _l, _name in enumerate(LAYERS):
    VARIANTS[f"only-{_name}-w"] = Variant(wbits=tuple(8 if i == _l else 0 for i in range(5)), abits=(0,) * 4)


def forward(sd, x, variant=None, scales=None):
    """Q-values and the four post-ReLU activations. Without a variant: the float network."""
    acts, h = [], x
    for l, p in enumerate(PREFIX):
        w, b = sd[p + ".weight"], sd[p + ".bias"]
        if l == 3:
            h = h.reshape(h.shape[0], -1)  # CHW flatten, as the float network
        if variant is not None and variant.wbits[l]:
            s_in = scales[l - 1] if l > 0 else None
            if s_in is not None and s_in.ndim:  # per-channel input scales folded into the weights
                reps = h.shape[1] // s_in.shape[0]
                f = s_in[None, :, None, None] if w.ndim == 4 else np.repeat(s_in, reps)[None, :]
                w = quantize_weights(w * f, variant.wbits[l]) / f
            else:
                w = quantize_weights(w, variant.wbits[l])
        h = conv3x3_s2(h, w, b) if w.ndim == 4 else h @ w.T + b
        if l < 4:
            h = np.maximum(h, 0.0)
            acts.append(h)
            if variant is not None and variant.abits[l]:
                h = fake_quant(h, scales[l], variant.abits[l])
    return h, acts


def load_frames(path):
    f = np.load(path)
    if f.ndim != 4 or f.shape[3] != 3 or f.dtype != np.uint8:
        sys.exit(f"int8_error_budget: {path}: expected N x H x W x 3 uint8 frames, got {f.dtype} {f.shape}")
    return (f.astype(np.float32) / 255.0).transpose(0, 3, 1, 2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model")
    ap.add_argument("calibration")
    ap.add_argument("frames")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    a = ap.parse_args()
    names = a.variants.split(",")
    bad = [n for n in names if n not in VARIANTS]
    if bad:
        sys.exit(f"int8_error_budget: unknown --variants {','.join(bad)} (known: {', '.join(VARIANTS)})")
    import slowfeat
    sd = {k: np.asarray(v, dtype=np.float32) for k, v in slowfeat.QNetwork.load(a.model).state_dict().items()}
    xc, xe = load_frames(a.calibration), load_frames(a.frames)
    q_float, _ = forward(sd, xe)
    greedy = q_float.argmax(1)
    _, calib_acts = forward(sd, xc)
    hidden_c = calib_acts[3].max(0)
    _, eval_acts = forward(sd, xe)
    hidden_e = eval_acts[3].max(0)
    print(f"{a.model}: {len(xc)} calibration frames, {len(xe)} evaluation frames")
    print(f"hidden units never active on the calibration frames: {int((hidden_c == 0).sum())} of {hidden_c.size}"
          f" ({int(((hidden_c == 0) & (hidden_e > 0)).sum())} of them active on the evaluation frames);"
          f" units above their calibration maximum on the evaluation frames: {int((hidden_e > hidden_c).sum())}")
    print(f"{'variant':20s} {'agreement':>10s} {'mean |dQ|':>10s}")
    for n in names:
        v = VARIANTS[n]
        scales = [act_scale(calib_acts[i], v.abits[i], v.per_channel[i]) if v.abits[i] else None for i in range(4)]
        q, _ = forward(sd, xe, v, scales)
        agree = 100.0 * float((q.argmax(1) == greedy).mean())
        print(f"{n:20s} {agree:9.2f} % {float(np.abs(q - q_float).mean()):10.4f}", flush=True)


if __name__ == "__main__":
    main()
