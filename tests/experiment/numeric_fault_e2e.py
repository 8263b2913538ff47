#!/usr/bin/env python3
"""Numerical faults: a NaN injected into the weights (SLOWFEAT_TEST_INJECT_NAN, the test-only
switch of host_sim/include/slowfeat/experiment/numeric_faults.h) stops `slowfeat train` with a
message naming the episode, the steps and the tensor, leaves a diagnostic learner blob, no
train_summary.json and no checkpoint after the fault; in a grid (`slowfeat run`) the faulty
job fails, the other jobs finish, and the run reports the failed job with the cause.

    numeric_fault_e2e.py SLOWFEAT TINY_PROFILE WORKDIR
"""
import glob
import os
import re
import shutil
import subprocess
import sys

from e2e_support import blob_ok, tiny_train

SLOWFEAT, PROFILE, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
TRAIN = tiny_train(5, 1, 2, 3)


def check(cond, msg):
    if not cond:
        sys.exit("FAIL: " + msg)


def run(args, inject=None):
    env = dict(os.environ)
    env.pop("SLOWFEAT_TEST_INJECT_NAN", None)
    if inject:
        env["SLOWFEAT_TEST_INJECT_NAN"] = inject
    return subprocess.run([SLOWFEAT] + args, capture_output=True, text=True, env=env)



shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)

# 1. One run: NaN after episode 3.
d = os.path.join(WORK, "train")
r = run(TRAIN + ["--out", d], inject="3")
text = r.stdout + r.stderr
check(r.returncode == 1, f"exit status {r.returncode}, want 1: {text}")
m = re.search(r"slowfeat: error: numerical fault in episode 3, environment step (\d+), gradient step (\d+): "
              r"the online network tensor 7\.weight\[0\] is NaN \(learner saved to (\S+)\)", text)
check(m, "no message naming the step and the tensor: " + text)
check("test fault injection" in text, "the injection did not announce itself")
diag = m.group(3)
check(diag == os.path.join(d, "state", "diagnostic-3.sfb") and os.path.exists(diag), f"diagnostic {diag} missing")
data = open(diag, "rb").read()
check(blob_ok(data) and b"dqn-learner" in data[:32], "the diagnostic is not a whole learner blob")
check(not os.path.exists(os.path.join(d, "train_summary.json")), "train_summary.json written by a failed run")
ckpts = sorted(os.listdir(os.path.join(d, "checkpoints")))
check(ckpts == ["episode-000001.sfb", "episode-000002.sfb"], f"checkpoints after the fault: {ckpts}")
# Without the fault the same command resumes from the state of episode 2 and finishes.
r = run(TRAIN + ["--out", d])
check(r.returncode == 0 and "from episode 2" in r.stdout, "resume after the fault: " + r.stdout + r.stderr)

# 2. A grid with the fault in one job: the others run to the end.
root = os.path.join(WORK, "grid")
RUN = ["run", "--profile", "quick", "--config", PROFILE, "--jobs", "2", "--set", "grid.modes=none,full"]
r = run(RUN + ["--out", root], inject="1@targets/none-N4")
text = r.stdout + r.stderr
check(r.returncode != 0, "a grid with a failed job exited 0")
check(re.search(r"train-none-N4-s1: exit status 1: slowfeat: error: numerical fault in episode 1, .*7\.weight\[0\] is NaN", text),
      "the failed job and its cause are not reported: " + text[-2000:])
done = sorted(os.path.basename(p)[:-5] for p in glob.glob(os.path.join(root, "jobs", "*.done")))
check(done == ["collect", "evaluate-full-N4-s1", "evaluate-source", "train-full-N4-s1", "train-source"],
      f"finished jobs: {done}")
check(not os.path.exists(os.path.join(root, "report.md")), "report.md written although a job failed")
check(os.path.exists(os.path.join(root, "targets", "none-N4-s1", "state", "diagnostic-1.sfb")), "no diagnostic in the grid")
final = os.path.join(root, "targets", "full-N4-s1", "checkpoints", "episode-000003.sfb")
check(os.path.exists(final) and blob_ok(open(final, "rb").read()), "the other target run has no final checkpoint")
print("numerical faults: ok")
