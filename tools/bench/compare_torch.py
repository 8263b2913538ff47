#!/usr/bin/python3
"""Runs the Q-network benchmarks of slowfeat (bench/nn_bench) and the same operations in
PyTorch in one invocation, and prints a table of medians and ratios.

    /usr/bin/python3 tools/bench/compare_torch.py [--bench build/host/bench/nn_bench] [--reps 7]
        [--threads 1,2] [--clock wall|cpu] [--rounds N]

--clock cpu times both sides by the CPU time of the timed process instead of the wall
clock: on a machine where other jobs share the core, wall times include the waits of
being descheduled (see tools/bench/README.md). The DQN train step is also run with PyTorch's
own bf16 path (forward + backward under torch.autocast("cpu", dtype=torch.bfloat16), the
loss, clipping and Adam in float32, as ours) against our DqnConfig::precision = bf16.

The PyTorch peer is set up at its best (see tools/bench/README.md): OpenBLAS (pthread
build, through LD_LIBRARY_PATH in the peer's own process), OPENBLAS_CORETYPE/OPENBLAS_L2_SIZE
unset for the peer only, torch.set_flush_denormal(True), matched thread counts
(torch.set_num_threads and OPENBLAS_NUM_THREADS), batch-1 inference traced and frozen, and
Adam as an in-place update (mul_/addcmul_/addcdiv_ into preallocated buffers: the same
numbers as torch.optim.Adam, which is much slower in Debian's torch 1.13).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OPENBLAS_DIR = "/usr/lib/x86_64-linux-gnu/openblas-pthread"
MACS = 4903424  # paper CNN, per frame (CnnShape::macs_per_frame)
CONV1_MACS = 32 * 32 * 16 * 27


def peer(threads, reps, clock):
    """Runs inside a child process with the peer's environment (torch threads = `threads`)."""
    import torch
    import torch.nn as tnn
    from threadpoolctl import threadpool_info

    torch.set_num_threads(threads)
    torch.set_flush_denormal(True)
    torch.manual_seed(0)

    def make():
        return tnn.Sequential(tnn.Conv2d(3, 16, 3, 2, 1), tnn.ReLU(), tnn.Conv2d(16, 32, 3, 2, 1), tnn.ReLU(),
                              tnn.Conv2d(32, 64, 3, 2, 1), tnn.ReLU(), tnn.Flatten(), tnn.Linear(4096, 512),
                              tnn.ReLU(), tnn.Linear(512, 9))

    online, target = make(), make()
    target.load_state_dict(online.state_dict())
    frames = torch.randint(0, 256, (64, 64, 64, 3), dtype=torch.uint8)

    def batch_input(n):
        return frames[:n].permute(0, 3, 1, 2).float().div_(255.0)

    now = time.process_time if clock == "cpu" else time.perf_counter

    def timeit(fn, inner):
        for _ in range(3):
            fn()
        out = []
        for _ in range(reps):
            t0 = now()
            for _ in range(inner):
                fn()
            out.append((now() - t0) / inner * 1e3)
        return statistics.median(out)

    res = {}
    with torch.inference_mode():
        x1 = batch_input(1)
        frozen = torch.jit.freeze(torch.jit.trace(make().eval(), x1))
        res["forward1"] = timeit(lambda: frozen(batch_input(1)), 50)
        eager = make().eval()
        res["forward1"] = min(res["forward1"], timeit(lambda: eager(batch_input(1)), 50))
        x32 = batch_input(32)
        frozen32 = torch.jit.freeze(torch.jit.trace(make().eval(), x32))
        # The peer's best of traced+frozen and eager (frozen graphs can pick slower conv paths).
        res["forward32"] = min(timeit(lambda: frozen32(batch_input(32)), 5), timeit(lambda: eager(batch_input(32)), 5))

    params = list(online.parameters())
    m = [torch.zeros_like(p) for p in params]
    v = [torch.zeros_like(p) for p in params]
    denom = [torch.zeros_like(p) for p in params]
    state = {"t": 0}
    actions = torch.randint(0, 9, (32,))
    rewards = torch.rand(32)
    not_done = (torch.rand(32) > 0.1).float()
    s, s2 = batch_input(32), frames[32:64].permute(0, 3, 1, 2).float().div_(255.0)

    def gradients(bf16):
        # bf16: PyTorch's mixed precision (autocast runs the convolutions and linear layers in
        # bf16 from bf16 copies of the float32 weights); Q-values, loss and targets in float32.
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            with torch.no_grad():
                y = rewards + 0.99 * not_done * target(s2).float().max(1).values
            q = online(s).float().gather(1, actions[:, None])[:, 0]
        loss = tnn.functional.smooth_l1_loss(q, y)
        for p in params:
            p.grad = None
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 10.0)

    def train_step(bf16=False):
        gradients(bf16)
        state["t"] += 1
        t = state["t"]
        bc1, bc2 = 1 - 0.9 ** t, 1 - 0.999 ** t
        with torch.no_grad():
            for p, mi, vi, di in zip(params, m, v, denom):
                g = p.grad
                mi.mul_(0.9).add_(g, alpha=0.1)
                vi.mul_(0.999).addcmul_(g, g, value=0.001)
                torch.sqrt(vi, out=di)
                di.div_(bc2 ** 0.5).add_(1e-8)
                p.addcdiv_(mi, di, value=-1e-3 / bc1)

    res["train32"] = timeit(train_step, 3)
    res["train32_bf16"] = timeit(lambda: train_step(True), 3)
    # Without Adam (the first measurement of autocast): forward + backward + clip.
    res["grad32"] = timeit(lambda: gradients(False), 3)
    res["grad32_bf16"] = timeit(lambda: gradients(True), 3)
    res["blas"] = [f"{i.get('internal_api')} {i.get('version')} {i.get('architecture')} threads={i.get('num_threads')}"
                   for i in threadpool_info() if i.get("user_api") == "blas"]
    res["torch"] = torch.__version__
    return res


def run_peer_once(torch_threads, blas_threads, reps, clock):
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    env.pop("OPENBLAS_L2_SIZE", None)
    env["LD_LIBRARY_PATH"] = OPENBLAS_DIR + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env["OPENBLAS_NUM_THREADS"] = str(blas_threads)
    env["OMP_NUM_THREADS"] = str(torch_threads)
    env["OMP_WAIT_POLICY"] = "PASSIVE"
    out = subprocess.run([sys.executable, __file__, "--peer", str(torch_threads), "--reps", str(reps), "--clock", clock],
                         env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def run_peer(threads, reps, clock):
    """1 thread: torch and OpenBLAS at 1. 2 threads: torch's OpenMP threads and OpenBLAS's
    pthreads fight when both use 2 cores, so the best of (2, 1), (1, 2) and (2, 2) counts."""
    if threads == 1:
        return run_peer_once(1, 1, reps, clock)
    runs = [run_peer_once(t, b, reps, clock) for t, b in ((2, 1), (1, 2), (2, 2))]
    best = dict(runs[0])
    for key in ("forward1", "forward32", "train32", "train32_bf16", "grad32", "grad32_bf16"):
        best[key] = min(r[key] for r in runs)
    return best


def run_ours(bench, reps, clock):
    out = subprocess.run([bench, f"--benchmark_repetitions={reps}", "--benchmark_report_aggregates_only=true",
                          "--benchmark_filter=Forward|TrainStep", "--benchmark_format=json"], check=True,
                         capture_output=True, text=True).stdout
    res = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median" and not b.get("error_occurred"):
            # ms (the benchmarks use kMillisecond); cpu_time is the calling thread's
            res[b["run_name"]] = b["cpu_time" if clock == "cpu" else "real_time"]
        elif b.get("error_occurred"):
            print(f"{b['run_name']}: skipped: {b.get('error_message')}")
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", default=os.path.join(ROOT, "build", "host", "bench", "nn_bench"))
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--threads", default="1,2", help="thread counts to run, e.g. 1 or 1,2")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    ap.add_argument("--rounds", type=int, default=1,
                    help="alternate ours and the peer this many times; ratios are taken round by round "
                         "and their median printed (pairing cancels the machine's drift between the sides)")
    ap.add_argument("--peer", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.peer:
        print(json.dumps(peer(args.peer, args.reps, args.clock)))
        return
    threads = [int(t) for t in args.threads.split(",")]
    if args.rounds < 1:
        sys.exit(f"compare_torch.py: --rounds {args.rounds}: expected 1 or more")
    rounds = []
    for _ in range(args.rounds):
        rounds.append((run_ours(args.bench, args.reps, args.clock),
                       {t: run_peer(t, args.reps, args.clock) for t in threads}))
    ours, peers = rounds[0]
    p1 = peers[threads[0]]
    print(f"PyTorch {p1['torch']}, BLAS: {'; '.join(p1['blas']) or 'none found'}; clock: {args.clock}")
    fwd = 2.0 * MACS
    train = 32 * (2 * fwd + 2.0 * (2 * MACS - CONV1_MACS))
    # (name, our benchmark, peer thread count, peer key, FLOPs)
    rows = []
    if 1 in peers:
        rows += [
            ("forward, batch 1 (torch: best of frozen/eager)", "BM_Forward/1/real_time", 1, "forward1", fwd),
            ("forward, batch 32 (1 thread)", "BM_Forward/32/real_time", 1, "forward32", 32 * fwd),
            ("DQN train step, batch 32, 1 thread", "BM_TrainStep/1/real_time", 1, "train32", train),
            ("  bf16 (ours) vs torch fp32", "BM_TrainStepBf16/1/real_time", 1, "train32", train),
            ("  bf16 (ours) vs torch autocast bf16", "BM_TrainStepBf16/1/real_time", 1, "train32_bf16", train),
        ]
    if 2 in peers:
        rows += [
            ("DQN train step, batch 32, 2 threads", "BM_TrainStep/2/real_time", 2, "train32", train),
            ("  bf16 (ours) vs torch fp32", "BM_TrainStepBf16/2/real_time", 2, "train32", train),
            ("  bf16 (ours) vs torch autocast bf16", "BM_TrainStepBf16/2/real_time", 2, "train32_bf16", train),
        ]
    if len(rounds) > 1:
        print(f"{len(rounds)} rounds, ours and the peer alternated; ms columns: medians over the rounds; "
              "speed-up: the median of the rounds' ratios [lowest, highest]")
    print(f"{'operation':48s} {'ours ms':>9s} {'torch ms':>9s} {'speed-up':>9s} {'our GFLOP/s':>12s} {'torch GFLOP/s':>14s}")
    for name, key, t, peer_key, flops in rows:
        pairs = [(o[key], p[t][peer_key]) for o, p in rounds if key in o]
        if not pairs:
            print(f"{name:48s} (missing {key})")
            continue
        mine = statistics.median(m for m, _ in pairs)
        theirs = statistics.median(x for _, x in pairs)
        ratios = sorted(x / m for m, x in pairs)
        spread = f" [{ratios[0]:.2f}, {ratios[-1]:.2f}]" if len(pairs) > 1 else ""
        print(f"{name:48s} {mine:9.3f} {theirs:9.3f} {statistics.median(ratios):8.2f}x {flops / mine * 1e-6:12.1f} "
              f"{flops / theirs * 1e-6:14.1f}{spread}")
    if len(rounds) > 1:
        for t in threads:
            cells = []
            for i, (o, p) in enumerate(rounds):
                ours_fp32 = o.get(f"BM_TrainStep/{t}/real_time", float("nan"))
                ours_bf16 = o.get(f"BM_TrainStepBf16/{t}/real_time", float("nan"))
                cells.append(f"{i + 1}: {ours_fp32:.2f}/{ours_bf16:.2f} vs {p[t]['train32']:.2f}/{p[t]['train32_bf16']:.2f}")
            print(f"train step, {t} thread(s), per round (ours fp32/bf16 vs torch fp32/autocast, ms): " + "; ".join(cells))
    for t, p in peers.items():
        print(f"torch, {t} thread(s), without Adam (forward + backward + clip): fp32 {p['grad32']:.3f} ms, "
              f"autocast bf16 {p['grad32_bf16']:.3f} ms ({p['grad32'] / p['grad32_bf16']:.2f}x); with Adam: "
              f"fp32 {p['train32']:.3f} ms, autocast bf16 {p['train32_bf16']:.3f} ms")
    if 1 in peers and 2 in peers and "BM_TrainStep/2/real_time" in ours:
        print(f"our 2-thread speed-up over 1 thread: "
              f"{ours['BM_TrainStep/1/real_time'] / ours['BM_TrainStep/2/real_time']:.2f}x; torch: "
              f"{peers[1]['train32'] / peers[2]['train32']:.2f}x")


if __name__ == "__main__":
    main()
