#!/usr/bin/python3
"""Batch-1 int8 inference of the paper Q-network: slowfeat's int8 policy (bench/quant_bench,
AVX-512 VNNI and portable paths), slowfeat's float path (bench/nn_bench BM_Forward/1), and
PyTorch's own int8 path with both quantized engines Debian's torch 1.13 has (oneDNN and
QNNPACK), measured in one invocation; prints medians, ratios and GOP/s.

    /usr/bin/python3 tools/bench/compare_torch_int8.py [--build build/host] [--reps 7]

The PyTorch peer at its best: eager post-training static quantisation (QuantStub/DeQuantStub,
conv+ReLU and linear+ReLU fused, the engine's default qconfig, calibrated on 64 frames), then
torch.jit.script + torch.jit.freeze; one thread (torch.set_num_threads(1), OMP_NUM_THREADS=1);
the float input's quantisation and the output's dequantisation are inside the timed call, as
ours includes the frame conversion. The median of `reps` timings of 200 calls each.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MACS = 4903424  # paper CNN, per frame (CnnShape::macs_per_frame)
OPS = 2.0 * MACS


def peer(engine, reps):
    import torch
    import torch.nn as tnn
    import torch.ao.quantization as tq

    torch.set_num_threads(1)
    torch.manual_seed(0)
    torch.backends.quantized.engine = engine

    class Net(tnn.Module):
        def __init__(self):
            super().__init__()
            self.quant, self.dequant = tq.QuantStub(), tq.DeQuantStub()
            self.c1, self.r1 = tnn.Conv2d(3, 16, 3, 2, 1), tnn.ReLU()
            self.c2, self.r2 = tnn.Conv2d(16, 32, 3, 2, 1), tnn.ReLU()
            self.c3, self.r3 = tnn.Conv2d(32, 64, 3, 2, 1), tnn.ReLU()
            self.f1, self.r4 = tnn.Linear(4096, 512), tnn.ReLU()
            self.f2 = tnn.Linear(512, 9)

        def forward(self, x):
            x = self.quant(x)
            x = self.r3(self.c3(self.r2(self.c2(self.r1(self.c1(x))))))
            x = self.r4(self.f1(torch.flatten(x, 1)))
            return self.dequant(self.f2(x))

    m = Net().eval()
    m = tq.fuse_modules(m, [["c1", "r1"], ["c2", "r2"], ["c3", "r3"], ["f1", "r4"]])
    m.qconfig = tq.get_default_qconfig(engine)
    tq.prepare(m, inplace=True)
    frames = torch.randint(0, 256, (64, 3, 64, 64), dtype=torch.uint8).float().div_(255.0)
    with torch.inference_mode():
        for i in range(64):
            m(frames[i:i + 1])
    tq.convert(m, inplace=True)
    with torch.inference_mode():
        frozen = torch.jit.freeze(torch.jit.script(m))
        x = frames[:1]
        for _ in range(20):
            frozen(x)
        out = []
        for _ in range(reps):
            t0 = time.perf_counter()
            for _ in range(200):
                frozen(x)
            out.append((time.perf_counter() - t0) / 200 * 1e3)
    return {"engine": engine, "ms": statistics.median(out), "torch": torch.__version__}


def run_peer(engine, reps):
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = "1"
    out = subprocess.run([sys.executable, __file__, "--peer", engine, "--reps", str(reps)], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def run_bench(path, flt, reps):
    out = subprocess.run([path, f"--benchmark_repetitions={reps}", "--benchmark_report_aggregates_only=true",
                          "--benchmark_format=json", f"--benchmark_filter={flt}"], check=True, capture_output=True,
                         text=True).stdout
    res = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            res[b["run_name"]] = b
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "host"))
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--peer", default="", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.peer:
        print(json.dumps(peer(args.peer, args.reps)))
        return
    ours = run_bench(os.path.join(args.build, "bench", "quant_bench"), "BM_Int8", args.reps)
    flt = run_bench(os.path.join(args.build, "bench", "nn_bench"), "BM_Forward/1/", args.reps)
    peers = [run_peer(e, args.reps) for e in ("onednn", "qnnpack")]
    vnni = ours.get("BM_Int8Forward/2/real_time")
    portable = ours.get("BM_Int8Forward/0/real_time")
    ffwd = flt.get("BM_Forward/1/real_time")
    print(f"PyTorch {peers[0]['torch']} (1 thread), paper Q-network, batch 1")
    print(f"{'implementation':44s} {'ms':>8s} {'GOP/s':>7s}")
    rows = []
    if vnni:
        rows.append(("slowfeat int8, avx512-vnni", vnni["real_time"]))
    if portable:
        rows.append(("slowfeat int8, portable", portable["real_time"]))
    if ffwd:
        rows.append(("slowfeat float32 (nn_bench BM_Forward/1)", ffwd["real_time"]))
    for p in peers:
        rows.append((f"PyTorch int8, {p['engine']} (scripted, frozen)", p["ms"]))
    for name, ms in rows:
        print(f"{name:44s} {ms:8.4f} {OPS / ms * 1e-6:7.1f}")
    if vnni:
        best = vnni["real_time"]
        if ffwd:
            print(f"int8 (vnni) vs our float: {ffwd['real_time'] / best:.2f}x faster (target >= 2x)")
        for p in peers:
            print(f"int8 (vnni) vs PyTorch {p['engine']}: {p['ms'] / best:.2f}x faster (target >= 1.5x)")
    layers = ours.get("BM_Int8Layers/real_time")
    if layers:
        print("per layer (vnni, us): " + ", ".join(f"{k[:-3]} {layers[k]:.1f}" for k in
                                                   ("conv1_us", "conv2_us", "conv3_us", "fc1_us", "head_us") if k in layers))


if __name__ == "__main__":
    main()
