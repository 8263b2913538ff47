#!/usr/bin/env python3
"""End to end on a tiny budget: `slowfeat train` uninterrupted, the same run killed with
SIGKILL (twice, at random points) and with SIGINT and then resumed, `slowfeat evaluate` of the
run, and the scripted policy on a hand-made set. Checks the files, that every resumed run
equals the uninterrupted one bit for bit, and the hand-checked value.

    train_evaluate_e2e.py SLOWFEAT WORKDIR
"""
import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time

from e2e_support import tiny_train

SLOWFEAT, WORK = sys.argv[1], sys.argv[2]
EPISODES = 12
TRAIN = tiny_train(EPISODES, 4, 2, 3)


def check(cond, msg):
    if not cond:
        sys.exit("FAIL: " + msg)


def run(args, **kw):
    return subprocess.run([SLOWFEAT] + args, capture_output=True, text=True, **kw)


def log_rows(d):
    path = os.path.join(d, "episodes.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [r for r in csv.reader(f)][1:]


def without_wall(rows):
    return [r[:-1] for r in rows]


def wait_for(proc, d, rows, need_state):
    while proc.poll() is None:
        states = os.listdir(os.path.join(d, "state")) if os.path.isdir(os.path.join(d, "state")) else []
        if len(log_rows(d)) >= rows and (not need_state or any(s.endswith(".sfb") for s in states)):
            return True
        time.sleep(0.005)
    return False


def read(path):
    with open(path, "rb") as f:
        return f.read()


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
rng = random.Random(2026)

# 1. The uninterrupted reference run.
ref = os.path.join(WORK, "ref")
r = run(TRAIN + ["--out", ref])
check(r.returncode == 0, "train failed: " + r.stdout + r.stderr)
check(f"{EPISODES} episodes done" in r.stdout, "summary line missing: " + r.stdout)
rows = log_rows(ref)
check(len(rows) == EPISODES and all(len(x) == 12 for x in rows), f"episodes.csv has {len(rows)} rows")
ckpts = sorted(os.listdir(os.path.join(ref, "checkpoints")))
check(ckpts == ["episode-000004.sfb", "episode-000008.sfb", "episode-000012.sfb"], f"checkpoints {ckpts}")
check(os.listdir(os.path.join(ref, "state")) == [], "resume states left after completion")
summary = json.load(open(os.path.join(ref, "train_summary.json")))
check(summary["episodes"] == EPISODES and summary["env_steps"] == int(rows[-1][9]), "train_summary.json")
manifest = json.load(open(os.path.join(ref, "run.json")))
check(manifest["stage"] == "train" and manifest["config"]["episodes"] == EPISODES and manifest["git_revision"],
      "run.json")
r = run(TRAIN + ["--out", ref])
check(r.returncode == 0 and "is complete" in r.stdout, "re-running a complete run: " + r.stdout)

# 2. SIGKILL at two random moments after a resume state exists, then resume to the end.
killed = os.path.join(WORK, "killed")
for attempt in range(2):
    p = subprocess.Popen([SLOWFEAT] + TRAIN + ["--out", killed], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    target = len(log_rows(killed)) + rng.randint(1, 3)
    if wait_for(p, killed, target, need_state=True):
        time.sleep(rng.uniform(0.0, 0.3))
        p.send_signal(signal.SIGKILL)
    p.wait()
    check(p.returncode in (-signal.SIGKILL, 0), f"killed run exited {p.returncode}")
r = run(TRAIN + ["--out", killed])
check(r.returncode == 0, "resume after SIGKILL failed: " + r.stdout + r.stderr)
for c in ckpts:
    check(read(os.path.join(ref, "checkpoints", c)) == read(os.path.join(killed, "checkpoints", c)),
          f"{c} differs after SIGKILL + resume")
check(without_wall(log_rows(ref)) == without_wall(log_rows(killed)), "episodes.csv differs after SIGKILL + resume")
leftovers = [os.path.join(dp, f) for dp, _, fs in os.walk(killed) for f in fs if ".tmp-" in f]
check(not leftovers, f"temporary files left: {leftovers}")

# 3. SIGINT: finish the episode, save, exit 130; the same command continues.
stopped = os.path.join(WORK, "sigint")
p = subprocess.Popen([SLOWFEAT] + TRAIN + ["--out", stopped], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
check(wait_for(p, stopped, 3, need_state=False), "run ended before SIGINT")
p.send_signal(signal.SIGINT)
out, err = p.communicate()
check(p.returncode == 130, f"SIGINT exit status {p.returncode}: {out} {err}")
check("interrupted after episode" in out, "no interruption message: " + out)
done = len(log_rows(stopped))
check(os.path.exists(os.path.join(stopped, "state", f"resume-{done:06d}.sfb")), f"no resume state at episode {done}")
r = run(TRAIN + ["--out", stopped])
check(r.returncode == 0 and f"resuming {stopped} from episode {done}" in r.stdout, "resume after SIGINT: " + r.stdout)
check(read(os.path.join(ref, "checkpoints", ckpts[-1])) == read(os.path.join(stopped, "checkpoints", ckpts[-1])),
      "final weights differ after SIGINT + resume")

# 4. The protocol on the run.
r = run(["evaluate", ref, "--validation-results", "2", "--test-results", "3"])
check(r.returncode == 0, "evaluate failed: " + r.stdout + r.stderr)
ev = json.load(open(os.path.join(ref, "evaluation.json")))
check([c["episode"] for c in ev["checkpoints"]] == [4, 8, 12], "evaluation.json checkpoints")
check(ev["best_checkpoint"] in [f"checkpoints/{c}" for c in ckpts], "best checkpoint")
best = max(ev["checkpoints"], key=lambda c: c["validation"]["all"]["path_pct"]["mean"])
check(best["episode"] == ev["best_episode"], "best is not the validation maximum")
for k in ("random", "scripted"):
    t = ev["reference"][k]["test"]
    check(t["results"] == 3 and t["all"]["configs"] == 4 and t["blocked"]["configs"] == 2, f"reference {k}")
with open(os.path.join(ref, "evaluation", "results.csv")) as f:
    res = list(csv.DictReader(f))
check(len(res) == (3 + 2) * (2 + 3), f"results.csv has {len(res)} rows")
check(all(0.0 <= float(x["path_pct_all"]) <= 100.0 for x in res), "path % outside [0, 100]")
png = read(os.path.join(ref, "evaluation", "learning_curve.png"))
check(png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000, "learning_curve.png is not a PNG")
# Cached: evaluating again recomputes nothing and gives the same file.
before = read(os.path.join(ref, "evaluation.json"))
r = run(["evaluate", ref, "--validation-results", "2", "--test-results", "3", "--no-plot"])
check(r.returncode == 0 and read(os.path.join(ref, "evaluation.json")) == before, "re-evaluation changed the results")
# A checkpoint's cached results name the float kernels that computed them: results cached by a
# build with other kernels (another machine's) are computed again, to the same file.
cached = os.path.join(ref, "evaluation", "episode-000008.json")
c = json.load(open(cached))
check(c["key"]["float_kernels"] == ev["float_kernels"], "the cache key does not name the float kernels")
c["key"]["float_kernels"] = "other-isa"
json.dump(c, open(cached, "w"))
r = run(["evaluate", ref, "--validation-results", "2", "--test-results", "3", "--no-plot"],
        env=dict(os.environ, SLOWFEAT_PROGRESS_INTERVAL="0"))
check(r.returncode == 0 and read(os.path.join(ref, "evaluation.json")) == before
      and json.load(open(cached))["key"]["float_kernels"] == ev["float_kernels"],
      "results cached with other float kernels were used: " + r.stdout[-300:])
# Its progress counts the checkpoints to compute (one of three) and estimates what is left.
out = r.stdout + r.stderr
check("evaluate episode 8 (checkpoint 1 of 1): result 1/5  ETA " in out
      and "evaluate episode 8 (checkpoint 1 of 1): result 5/5  ETA 0s" in out
      and "evaluate episode 4" not in out, "the re-evaluation's progress: " + out[-600:])
# Runs side by side (tools/plot/compare_runs.py): a PNG; a malformed --run refused, nothing written.
compare = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "plot", "compare_runs.py")
side = os.path.join(WORK, "compare.png")
r = subprocess.run([sys.executable, compare, "--run", f"a={ref}", "--run", f"b={ref}", "--window", "3", "--out", side],
                   capture_output=True, text=True)
check(r.returncode == 0 and read(side)[:8] == b"\x89PNG\r\n\x1a\n", "compare_runs.py: " + r.stderr)
bad = os.path.join(WORK, "compare_bad.png")
r = subprocess.run([sys.executable, compare, "--run", ref, "--out", bad], capture_output=True, text=True)
check(r.returncode != 0 and "LABEL=RUN_DIR" in r.stderr and not os.path.exists(bad), "compare_runs.py took a bad --run")

# 5. The scripted policy on a hand-made set, without exploration: the free configuration
# (0.60 m straight along +x) is reached; in the blocked one the obstacle stands across the
# path with its face at x = -0.04, the tip disc (3 cm) stops at contact, x = -0.07, and
# stays there: 100 * (0.60 - 0.37) / 0.60 = 38.33 % of the path. Mean: 69.17 %.
hand = os.path.join(WORK, "hand.json")
free = {"task": "primary", "tip_start": [-0.30, 0.0], "goal": [0.30, 0.0], "obstacle_position": [0.0, 0.15],
        "obstacle_angle": 0.0, "distractor_colour_seed": 42,
        "distractors": [{"position": [-0.2, -0.35], "velocity": [0.01, 0.0]},
                        {"position": [0.0, -0.35], "velocity": [0.0, 0.01]},
                        {"position": [0.2, -0.35], "velocity": [-0.006, 0.008]}]}
blocked = dict(free, obstacle_position=[0.0, 0.0], obstacle_angle=1.5707963267948966)
json.dump({"format": "slowfeat.sim.configs", "version": 1, "task": "primary", "configs": [free, blocked]},
          open(hand, "w"))
out = os.path.join(WORK, "scripted")
r = run(["evaluate", "--policy", "scripted", "--task", "primary", "--configs", hand, "--epsilon", "0",
         "--test-results", "1", "--out", out])
check(r.returncode == 0, "scripted evaluation failed: " + r.stdout + r.stderr)
t = json.load(open(os.path.join(out, "evaluation.json")))["test"]
got = t["all"]["path_pct"]["mean"]
check(t["free"]["path_pct"]["mean"] == 100.0 and t["free"]["success_pct"]["mean"] == 100.0, "free configuration")
check(abs(t["blocked"]["path_pct"]["mean"] - 100 * (0.60 - 0.37) / 0.60) < 1e-3,
      f"blocked configuration: {t['blocked']['path_pct']['mean']} % (hand-checked 38.333 %)")
check(abs(got - (100 + 100 * 0.23 / 0.60) / 2) < 1e-3, f"mean {got}")
check(t["blocked"]["stuck_pct"]["mean"] == 100.0, "the blocked episode is not counted as stuck")
print("train/evaluate end to end: ok")
