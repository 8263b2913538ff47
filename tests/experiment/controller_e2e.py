#!/usr/bin/env python3
"""Transfer mode `controller` end to end on the host (docs/controller.md): a short run with the
compact golden weights as the source, evaluated by the protocol; the same seed gives the same
bits in another directory, another seed does not; an interrupted run started again ends with
the weights of an uninterrupted one; a changed backbone and bad settings are refused, naming
the file or the setting, with nothing created.

    controller_e2e.py SLOWFEAT SOURCE_WEIGHTS WORKDIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

SLOWFEAT, SOURCE, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
TINY = ["--task", "secondary", "--configs", "4", "--transfer", "controller", "--source", SOURCE,
        "--checkpoint-every", "2", "--set", "controller.learning_starts=60", "--set", "controller.snapshot_every=40",
        "--set", "controller.calibration_frames=32", "--set", "evaluation.validation_configs=3",
        "--set", "evaluation.test_configs=3", "--set", "evaluation.validation_results=1",
        "--set", "evaluation.test_results=2"]
failures = []


def run(args, **kw):
    return subprocess.run([SLOWFEAT] + args, capture_output=True, text=True, **kw)


def fail(msg):
    failures.append(msg)


def read(p):
    return open(p, "rb").read()


def log_rows(d):
    # episodes.csv without the wall-time column
    return [",".join(l.split(",")[:-1]) for l in open(os.path.join(d, "episodes.csv")).read().splitlines()]


a, b, c = (os.path.join(WORK, n) for n in ("a", "b", "c"))
for d, seed in ((a, "1"), (b, "1"), (c, "2")):
    r = run(["train", "--episodes", "4", "--seed", seed, "--out", d] + TINY)
    if r.returncode != 0:
        sys.exit(f"train {d} failed: {r.stdout[-2000:]} {r.stderr[-2000:]}")
for f in ("checkpoints/episode-000002.sfb", "checkpoints/episode-000004.sfb", "backbone.sfb", "train_summary.json"):
    if not os.path.exists(os.path.join(a, f)):
        fail(f"{a}/{f} missing")
if read(os.path.join(a, "checkpoints/episode-000004.sfb")) != read(os.path.join(b, "checkpoints/episode-000004.sfb")):
    fail("the same seed gave other final weights")
if log_rows(a) != log_rows(b):
    fail("the same seed gave another episodes.csv")
if read(os.path.join(a, "checkpoints/episode-000004.sfb")) == read(os.path.join(c, "checkpoints/episode-000004.sfb")):
    fail("another seed gave the same final weights (the comparison cannot fail)")
summary = json.load(open(os.path.join(a, "train_summary.json")))
res = summary.get("controller", {})
if not (res.get("head_params") == 841 and res.get("ring_transitions", 0) > 1000 and res.get("ram_bytes", 1 << 30) <= 262144):
    fail(f"train_summary.json resources: {res}")
run_json = json.load(open(os.path.join(a, "run.json")))
if run_json["transfer_inputs"].get("backbone", {}).get("file") != os.path.abspath(os.path.join(a, "backbone.sfb")):
    fail(f"run.json does not pin the quantised backbone: {run_json['transfer_inputs']}")

# The protocol.
r = run(["evaluate", a, "--no-plot"])
if r.returncode != 0 or "best checkpoint by validation" not in r.stdout:
    fail(f"evaluate: exit {r.returncode}: {r.stdout[-1500:]} {r.stderr[-1500:]}")
else:
    ev = json.load(open(os.path.join(a, "evaluation.json")))
    if len(ev["checkpoints"]) != 2 or not (0.0 <= ev["test"]["all"]["path_pct"]["mean"] <= 100.0):
        fail(f"evaluation.json: {len(ev['checkpoints'])} checkpoints, test {ev['test']['all']['path_pct']}")

# Interrupted (SIGINT after the first checkpoint), then the same command: the same final weights.
d = os.path.join(WORK, "interrupted")
args = ["train", "--episodes", "60", "--seed", "1", "--out", d] + TINY
p = subprocess.Popen([SLOWFEAT] + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
deadline = time.time() + 120
while time.time() < deadline and p.poll() is None and not os.path.exists(os.path.join(d, "checkpoints", "episode-000002.sfb")):
    time.sleep(0.005)
p.send_signal(signal.SIGINT)
code = p.wait()
r = run(args)
full = os.path.join(WORK, "full")
r2 = run(["train", "--episodes", "60", "--seed", "1", "--out", full] + TINY)
if r.returncode != 0 or r2.returncode != 0:
    fail(f"re-run after SIGINT (exit {code} at first): {r.stdout[-800:]} {r.stderr[-800:]}")
elif read(os.path.join(d, "checkpoints/episode-000060.sfb")) != read(os.path.join(full, "checkpoints/episode-000060.sfb")):
    fail("the re-run of an interrupted controller run ends with other weights than an uninterrupted one")
r = run(args)
if r.returncode != 0 or "is complete" not in r.stdout:
    fail(f"a complete controller run is not recognised: {r.stdout[-500:]}")

# Refusals: nothing created, the file or setting named.
def refused(extra, status, *needles, out=None):
    out = out or os.path.join(WORK, "refused")
    r = run(["train", "--episodes", "2", "--out", out] + TINY + extra)
    text = r.stdout + r.stderr
    if r.returncode != status or any(n not in text for n in needles):
        fail(f"{extra}: exit {r.returncode} (want {status}), want {needles}, got {text.strip()[-600:]}")
    if out.endswith("refused") and os.path.exists(out) and os.listdir(out) not in ([], [".lock"]):
        fail(f"{extra}: a refused command left files in {out}: {os.listdir(out)}")


refused(["--projection", os.path.join(a, "backbone.sfb")], 2, "learns its projection online")
refused(["--set", "controller.k=40"], 2, "controller.k (40) exceeds controller.whitening (32)")
refused(["--set", "controller.replay=4"], 2, "controller.replay is smaller than controller.batch")
refused(["--set", "controller.learner_arena_bytes=8192"], 1, "controller.learner_arena_bytes = 8192")
r = run(["train", "--task", "secondary", "--configs", "4", "--transfer", "controller", "--out", os.path.join(WORK, "nosrc")])
if r.returncode != 2 or "needs transfer.source" not in r.stderr:
    fail(f"no --source: exit {r.returncode}: {r.stderr.strip()}")
# The pinned backbone changed: the run refuses to continue, naming it.
with open(os.path.join(b, "backbone.sfb"), "r+b") as f:
    f.seek(100)
    byte = f.read(1)
    f.seek(100)
    f.write(bytes([byte[0] ^ 1]))
os.remove(os.path.join(b, "train_summary.json"))
r = run(["train", "--episodes", "4", "--seed", "1", "--out", b] + TINY)
if r.returncode != 1 or "int8 backbone" not in r.stderr or "changed since this run started" not in r.stderr:
    fail(f"changed backbone: exit {r.returncode}: {r.stderr.strip()}")

for f in failures:
    print("FAIL:", f)
if failures:
    sys.exit(1)
print("controller e2e: deterministic, evaluated, resumable by re-running, refusals named")
