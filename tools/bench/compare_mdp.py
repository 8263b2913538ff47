#!/usr/bin/python3
"""Benchmark slowfeat's PCA / exact SFA / IncSFA against MDP 3.6 and scikit-learn, same data,
same machine, same invocation; peers run once on OpenBLAS and once on the reference (netlib)
BLAS, with the same thread count as ours (1 by default: slowfeat's solvers are single-threaded).

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 tools/bench/compare_mdp.py \
        [--bench build/host/bench/features_bench] [--bench build/host-native/bench/features_bench] \
        [--slowfeat build/host/host_sim/slowfeat] [--repeats 5] [--threads 1]

Prints a Markdown table: median wall time (or updates per second), ours vs peer, ratio.
Peers: MDP SFANode (train per trajectory + stop_training + execute, float64 and float32 input),
sklearn PCA (fit + transform; svd_solver="full" and the default), MDP IncSFANode (updates/s,
D=512, whitening 200, k=100). Convergence: ours and IncSFANode on the same stationary stream,
|corr| per component against MDP SFANode after the stream.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

T_TRAJ, T_LEN, D, K = 20, 1000, 512, 100
NETLIB_DIRS = "/usr/lib/x86_64-linux-gnu/blas:/usr/lib/x86_64-linux-gnu/lapack"


def make_data(path_x, path_l):
    """Post-ReLU-like activations: 64 AR(1) latents of different time constants, mixed into 512."""
    rng = np.random.default_rng(42)
    latent = 64
    mix = rng.standard_normal((latent, D)) / 8.0
    rate = 0.002 * 1.08 ** np.arange(latent)
    rows = []
    for _ in range(T_TRAJ):
        s = np.zeros((T_LEN, latent))
        cur = rng.standard_normal(latent)
        noise = rng.standard_normal((T_LEN, latent)) * np.sqrt(2 * rate)
        for t in range(T_LEN):
            cur = (1 - rate) * cur + noise[t]
            s[t] = cur
        x = s @ mix + 0.05 * rng.standard_normal((T_LEN, D)) + 0.1
        rows.append(np.maximum(x, 0.0))
    np.save(path_x, np.concatenate(rows).astype(np.float32))
    np.save(path_l, np.full(T_TRAJ, T_LEN, dtype=np.int64))


def make_stream(n, d, seed):
    """Stationary stream for the IncSFA convergence check: 6 sines mixed into d dims + noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n, dtype=np.float64)
    freqs = 0.004 * 2.3 ** np.arange(6)
    src = np.sin(2 * np.pi * freqs[None, :] * t[:, None] + rng.uniform(0, 2 * np.pi, 6)[None, :])
    x = src @ rng.standard_normal((6, d)) + 0.05 * rng.standard_normal((n, d))
    return x.astype(np.float32)


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(min(times)), float(max(times))


def blas_library():
    with open("/proc/self/maps") as f:
        libs = {line.split()[-1] for line in f if "blas" in line or "lapack" in line}
    return sorted(os.path.basename(p) + " (" + os.path.dirname(p) + ")" for p in libs if p.startswith("/"))


def peer_worker(args):
    import warnings
    warnings.filterwarnings("ignore")
    import mdp
    from sklearn.decomposition import PCA
    x32 = np.load(args.x)
    lengths = np.load(args.l)
    x64 = x32.astype(np.float64)
    out = {"blas": blas_library()}

    def sfa(x):
        node = mdp.nodes.SFANode(output_dim=K)
        start = 0
        for n in lengths:
            node.train(x[start:start + n])
            start += n
        node.stop_training()
        return node.execute(x)

    out["sfa_f64"] = median_time(lambda: sfa(x64), args.repeats)
    out["sfa_f32"] = median_time(lambda: sfa(x32), args.repeats)
    out["pca_full_f64"] = median_time(lambda: PCA(K, svd_solver="full").fit(x64).transform(x64), args.repeats)
    out["pca_default_f64"] = median_time(lambda: PCA(K).fit(x64).transform(x64), args.repeats)
    out["pca_full_f32"] = median_time(lambda: PCA(K, svd_solver="full").fit(x32).transform(x32), args.repeats)
    # IncSFANode: one update per sample; time a short stream after a warm-up.
    node = mdp.nodes.IncSFANode(whitening_output_dim=200, output_dim=K, eps=0.05)
    node.train(x64[:50])
    n = 200
    t0 = time.perf_counter()
    node.train(x64[50:50 + n])
    out["incsfa_updates_per_s"] = n / (time.perf_counter() - t0)
    print(json.dumps(out))


def run_peers(args, blas):
    env = dict(os.environ)
    for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[k] = str(args.threads)
    if blas == "netlib":
        env["LD_LIBRARY_PATH"] = NETLIB_DIRS
    cmd = [sys.executable, os.path.abspath(__file__), "--peer-worker", "--x", args.x, "--l", args.l,
           "--repeats", str(args.repeats)]
    res = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def run_ours(bench, args):
    cmd = [bench, "--features_x=" + args.x, "--features_lengths=" + args.l, "--features_k=%d" % K,
           "--benchmark_repetitions=%d" % args.repeats, "--benchmark_format=json",
           "--benchmark_filter=BM_SfaExact|BM_PcaExact|BM_IncSfaUpdate|BM_MomentsAccumulate|BM_SfaSolve|BM_Apply"]
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    data = json.loads(res.stdout)
    med = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name = b["run_name"].split("/")[0] + ("/" + b["run_name"].split("/")[1] if "IncSfa" in b["run_name"] else "")
        scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9}[b["time_unit"]]
        med[name] = {"seconds": b["real_time"] * scale, "items_per_second": b.get("items_per_second"),
                     "state_bytes": b.get("state_bytes")}
    return med


def convergence(args):
    """Ours (CLI) and MDP IncSFANode on one stationary stream vs MDP SFANode."""
    import warnings
    warnings.filterwarnings("ignore")
    import mdp
    n, d, k = 60000, 10, 5
    x = make_stream(n, d, 21)
    with tempfile.TemporaryDirectory() as tmp:
        np.save(os.path.join(tmp, "x.npy"), x)
        np.save(os.path.join(tmp, "l.npy"), np.array([n], dtype=np.int64))
        subprocess.run([args.slowfeat, "features", "fit", "--method", "incsfa", "--input", os.path.join(tmp, "x.npy"),
                        "--lengths", os.path.join(tmp, "l.npy"), "-k", str(k), "--whitening-dim", str(d), "--out",
                        os.path.join(tmp, "inc")], check=True, capture_output=True)
        ours = np.load(os.path.join(tmp, "inc", "features.npy"))
    x64 = x.astype(np.float64)
    ref = mdp.nodes.SFANode(output_dim=k)
    ref.train(x64)
    ref.stop_training()
    y_ref = ref.execute(x64)
    t0 = time.perf_counter()
    inc = mdp.nodes.IncSFANode(whitening_output_dim=d, output_dim=k, eps=0.05)
    inc.train(x64)
    mdp_seconds = time.perf_counter() - t0
    y_mdp = inc.execute(x64)
    # The same node with gamma = 5 (above the bound 4 of the whitened-derivative eigenvalues).
    inc5 = mdp.nodes.IncSFANode(whitening_output_dim=d, output_dim=k, eps=0.05)
    inc5.train(x64[:2])
    inc5.mcanode.gamma = 5.0
    inc5.train(x64[2:])
    y_mdp5 = inc5.execute(x64)

    def corr(a, b):
        return [abs(np.corrcoef(a[:, j], b[:, j])[0, 1]) for j in range(k)]
    return {"ours": corr(ours, y_ref), "mdp_incsfa": corr(y_mdp, y_ref), "mdp_incsfa_g5": corr(y_mdp5, y_ref),
            "samples": n, "mdp_seconds": mdp_seconds}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", action="append", help="features_bench binaries (several: e.g. SSE2 and native)")
    ap.add_argument("--slowfeat", default="build/host/host_sim/slowfeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--peer-worker", action="store_true")
    ap.add_argument("--x")
    ap.add_argument("--l")
    args = ap.parse_args()
    if args.peer_worker:
        peer_worker(args)
        return
    benches = args.bench or ["build/host/bench/features_bench"]
    with tempfile.TemporaryDirectory() as tmp:
        args.x, args.l = os.path.join(tmp, "x.npy"), os.path.join(tmp, "l.npy")
        make_data(args.x, args.l)
        ours = {b: run_ours(b, args) for b in benches}
        peers = {blas: run_peers(args, blas) for blas in ("openblas", "netlib")}
        conv = convergence(args) if os.path.exists(args.slowfeat) else None
    print("data: %d trajectories x %d steps x %d channels (float32), k = %d, threads = %d, median of %d"
          % (T_TRAJ, T_LEN, D, K, args.threads, args.repeats))
    for blas, p in peers.items():
        print("peer BLAS %s: %s" % (blas, ", ".join(p["blas"])))
    print()
    print("| task | ours (%s) | peer | peer time | ratio peer/ours |" % ", ".join(os.path.basename(os.path.dirname(os.path.dirname(b))) for b in benches))
    print("| --- | --- | --- | --- | --- |")
    rows = [("exact SFA train+solve+execute", "BM_SfaExact", [("MDP SFANode f64", "sfa_f64"), ("MDP SFANode f32", "sfa_f32")]),
            ("PCA fit+transform", "BM_PcaExact", [("sklearn PCA full f64", "pca_full_f64"),
                                                  ("sklearn PCA default f64", "pca_default_f64"),
                                                  ("sklearn PCA full f32", "pca_full_f32")])]
    for task, ours_key, peer_keys in rows:
        for label, key in peer_keys:
            for blas, p in peers.items():
                ours_s = [ours[b][ours_key]["seconds"] for b in benches]
                ratios = " / ".join("%.2fx" % (p[key][0] / s) for s in ours_s)
                print("| %s | %s | %s (%s) | %.3f s [%.3f-%.3f] | %s |" % (
                    task, " / ".join("%.3f s" % s for s in ours_s), label, blas, p[key][0], p[key][1], p[key][2], ratios))
    for blas, p in peers.items():
        for wd in ("BM_IncSfaUpdate/0", "BM_IncSfaUpdate/100"):
            rates = [ours[b][wd]["items_per_second"] for b in benches]
            print("| IncSFA updates/s D=512 k=100 whitening %s (state %d B) | %s | MDP IncSFANode whitening 200 (%s) | %.0f /s | %s |" % (
                "200" if wd.endswith("/0") else "100", ours[benches[0]][wd]["state_bytes"],
                " / ".join("%.0f /s" % r for r in rates), blas, p["incsfa_updates_per_s"],
                " / ".join("%.0fx" % (r / p["incsfa_updates_per_s"]) for r in rates)))
    print()
    for b in benches:
        o = ours[b]
        print("%s: moments %.3f s, SFA solve %.3f s, apply f32 %.2f us/sample, Q15 %.2f us/sample" % (
            b, o["BM_MomentsAccumulate"]["seconds"], o["BM_SfaSolve"]["seconds"],
            o["BM_ApplyF32"]["seconds"] * 1e6, o["BM_ApplyQ15"]["seconds"] * 1e6))
    if conv:
        print()
        print("IncSFA convergence, stationary stream of %d samples (D=10, 6 sines + noise), |corr| with MDP SFANode:" % conv["samples"])
        print("| component | slowfeat IncSFA (defaults) | MDP IncSFANode (defaults, gamma 1) | MDP IncSFANode, gamma 5 |")
        print("| --- | --- | --- | --- |")
        for j, (a, b, c) in enumerate(zip(conv["ours"], conv["mdp_incsfa"], conv["mdp_incsfa_g5"])):
            print("| %d | %.4f | %.4f | %.4f |" % (j, a, b, c))
        print("(MDP IncSFANode took %.1f s for the stream)" % conv["mdp_seconds"])


if __name__ == "__main__":
    main()
