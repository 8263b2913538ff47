#!/usr/bin/env python3
"""The shipped source policy (models/<name>, tools/models/ship_source.sh) as a user meets it:
it loads and, re-evaluated here, reproduces its recorded protocol results (one validation
and one test result of the recorded ones, same seeds; bit for bit on the instruction set it
was evaluated with); it is a source for transfer
(`train --source`) and for `collect`; `render --policy` plays it into a valid GIF; a bad
--policy is refused naming it; the named profiles transfer from it.

    shipped_model_e2e.py SLOWFEAT MODEL_DIR WORKDIR
"""
import json
import os
import shutil
import subprocess
import sys

SLOWFEAT, MODEL, WORK = sys.argv[1], sys.argv[2], sys.argv[3]


def check(cond, msg):
    if not cond:
        sys.exit("FAIL: " + msg)


def run(args):
    r = subprocess.run([SLOWFEAT] + args, capture_output=True, text=True)
    return r


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
ev = json.load(open(os.path.join(MODEL, "evaluation.json")))
best = ev["best_checkpoint"]
check(os.path.exists(os.path.join(MODEL, best)), f"{MODEL} lacks its best checkpoint {best}")
episode = ev["best_episode"]
recorded = json.load(open(os.path.join(MODEL, "evaluation", f"episode-{episode:06d}.json")))["results"]

# 1. Re-evaluate the best checkpoint with one validation and one test result: the first
#    recorded result of each (the same seeds) must come out identical when this build's float
#    kernels have the instruction set the model was evaluated with (evaluation.json,
#    "float_kernels"; `slowfeat info`). Another ISA sums the products in another order, which
#    flips the greedy action at a near tie now and then: the result must then agree within
#    3 points of the path and 5 of success (a flipped episode moves a 100-configuration mean
#    by about 1 point).
info = run(["info"]).stdout
isa = [l.split(":", 1)[1].strip() for l in info.splitlines() if l.startswith("float kernels:")]
check(len(isa) == 1, "slowfeat info does not name the float kernels' ISA:\n" + info)
exact = ev.get("float_kernels") == isa[0]
copy = os.path.join(WORK, "model")
shutil.copytree(MODEL, copy)
r = run(["evaluate", copy, "--validation-results", "1", "--test-results", "1", "--no-plot"])
check(r.returncode == 0, "evaluate failed: " + r.stderr[-2000:])
again = json.load(open(os.path.join(copy, "evaluation", f"episode-{episode:06d}.json")))["results"]
for split in ("validation", "test"):
    a, b = again[split][0], recorded[split][0]
    if exact:
        check(a == b, f"{split} result 0 differs from the recorded one ({isa[0]} kernels both):\n{a}\n{b}")
    else:
        check(a["seed"] == b["seed"] and abs(a["all"]["path_pct"] - b["all"]["path_pct"]) <= 3.0 and
              abs(a["all"]["success_pct"] - b["all"]["success_pct"]) <= 5.0,
              f"{split} result 0 ({isa[0]} kernels; the model was evaluated with {ev.get('float_kernels')}) is "
              f"not within 3 points of path / 5 of success of the recorded one:\n{a}\n{b}")
print(f"re-evaluation: {'bit for bit' if exact else 'within tolerance'} ({isa[0]} kernels, recorded "
      f"{ev.get('float_kernels')})")

# 2. A source for transfer and for collect: the run pins the model by its content id (FNV-1a
# of the bytes, host/files.h; not its CRC-32, which is the same for every blob).
def content_id(data):
    h = 2166136261
    for b in data:
        h = ((h ^ b) * 16777619) & 0xFFFFFFFF
    return h


model_id = content_id(open(os.path.join(MODEL, best), "rb").read())
t = os.path.join(WORK, "transfer")
r = run(["train", "--task", "secondary", "--configs", "4", "--episodes", "1", "--transfer", "full", "--source", MODEL,
         "--set", "dqn.replay_capacity=300", "--set", "dqn.learning_starts=100", "--out", t])
check(r.returncode == 0, "train --source MODEL failed: " + r.stderr[-2000:])
inputs = json.load(open(os.path.join(t, "run.json")))["transfer_inputs"]
check(inputs["source_id"] == model_id and inputs["k"] == 512, f"transfer inputs: {inputs}")
c = os.path.join(WORK, "collect")
r = run(["collect", MODEL, "--episodes", "2", "--out", c])
check(r.returncode == 0, "collect MODEL failed: " + r.stderr[-2000:])
check(json.load(open(os.path.join(c, "run.json")))["config"]["source_id"] == model_id,
      "collect did not pin the model's content id")

# 3. render --policy MODEL writes a GIF of the episode.
out = os.path.join(WORK, "render")
r = run(["render", "--policy", MODEL, "--configs", os.path.join(MODEL, "configs", "test.json"), "--index", "1",
         "--steps", "30", "--out", out])
check(r.returncode == 0 and "best checkpoint" in r.stdout, "render --policy MODEL failed: " + r.stdout + r.stderr)
gif = open(os.path.join(out, "episode.gif"), "rb").read()
check(gif[:6] == b"GIF89a" and gif.count(b"\x21\xf9\x04") >= 30 and gif.endswith(b"\x3b"),
      f"episode.gif is not an animation of 31 frames ({gif.count(b'!' + bytes([0xf9, 4]))} graphic control blocks)")
r = run(["render", "--policy", os.path.join(WORK, "no-such-model"), "--out", os.path.join(WORK, "r2")])
check(r.returncode == 2 and "no-such-model" in r.stderr and not os.path.exists(os.path.join(WORK, "r2")),
      "a missing --policy was not refused naming it: " + r.stderr)
# 4. Both named profiles transfer from the shipped model (resolved against the working
#    directory): no source stage in the plan; `--set source_model=` brings it back; run from
#    elsewhere, the missing default is refused with what to do.
root = os.path.dirname(os.path.dirname(os.path.abspath(MODEL)))
COMPACT = os.path.join(root, "models", "source-primary-compact")
for profile, shipped in (("quick", COMPACT), ("paper", os.path.abspath(MODEL))):
    plan = os.path.join(WORK, "plan-" + profile)
    r = subprocess.run([SLOWFEAT, "plan", "--profile", profile, "--out", plan], capture_output=True, text=True, cwd=root)
    check(r.returncode == 0, f"plan --profile {profile} failed: " + r.stderr[-2000:])
    jobs = open(os.path.join(plan, "plan", "jobs.tsv")).read()
    check("train-source" not in jobs and shipped in jobs,
          f"plan --profile {profile} does not transfer from {shipped}:\n{jobs[:1500]}")
    own = os.path.join(WORK, "plan-own-" + profile)
    r = subprocess.run([SLOWFEAT, "plan", "--profile", profile, "--set", "source_model=", "--out", own],
                       capture_output=True, text=True, cwd=root)
    check(r.returncode == 0 and "train-source" in open(os.path.join(own, "plan", "jobs.tsv")).read(),
          f"plan --profile {profile} --set source_model= has no source stage: " + r.stderr[-2000:])
# A source whose network is not source.network is refused before the root is created (k and the
# resources table are computed from source.network).
r = subprocess.run([SLOWFEAT, "plan", "--profile", "quick", "--source", os.path.abspath(MODEL),
                    "--out", os.path.join(WORK, "plan-mismatch")], capture_output=True, text=True, cwd=root)
check(r.returncode == 2 and "source.network" in r.stderr and "'compact'" in r.stderr
      and not os.path.exists(os.path.join(WORK, "plan-mismatch")),
      "a paper-network source for the compact quick profile was not refused before creating the root: " + r.stderr)
r = subprocess.run([SLOWFEAT, "plan", "--profile", "quick", "--out", os.path.join(WORK, "plan-elsewhere")],
                   capture_output=True, text=True, cwd=WORK)
check(r.returncode == 2 and "models/source-primary" in r.stderr and "--set source_model=" in r.stderr
      and not os.path.exists(os.path.join(WORK, "plan-elsewhere")),
      "a missing shipped source was not refused with what to do, before creating the root: " + r.stderr)
print("shipped model: ok")
