"""tools/results/learning_speed.py on a hand-made run root: the episode at which the training
success rate over the window first reaches each level, counted by hand; a run that never reaches
a level, a run without evaluation.json (not finished: skipped), and the refusals.

    learning_speed_test.py TOOLS_RESULTS_DIR SCRATCH_DIR
"""
import json
import os
import shutil
import subprocess
import sys

tool = os.path.join(sys.argv[1], "learning_speed.py")
scratch = sys.argv[2]
shutil.rmtree(scratch, ignore_errors=True)


def write_run(root, name, mode, configs, seed, reached, test_path, evaluated=True):
    d = os.path.join(root, "targets", name)
    os.makedirs(d)
    with open(os.path.join(d, "episodes.csv"), "w") as f:
        f.write("episode,config,reached,steps\n")
        for i, r in enumerate(reached):
            f.write(f"{i + 1},0,{r},200\n")
    with open(os.path.join(d, "run.json"), "w") as f:
        json.dump({"config": {"configs": configs, "seed": seed, "transfer": {"mode": mode}}}, f)
    if evaluated:
        with open(os.path.join(d, "evaluation.json"), "w") as f:
            json.dump({"test": {"all": {"path_pct": {"mean": test_path}}}}, f)


def run(*args):
    return subprocess.run(["/usr/bin/python3", tool, *args], capture_output=True, text=True)


root = os.path.join(scratch, "root")
# 201 failures, then successes: over the last 50 episodes the rate reaches 25 of 50 at episode
# 226 and 40 of 50 at episode 241; the last 500 episodes (of 600) hold 101 failures: 79.8 %.
write_run(root, "full-N50-s1", "full", 50, 1, [0] * 201 + [1] * 399, 74.3)
# Alternating: 25 of every 50, so 50 % at episode 50 (the first whole window), never 80 %.
write_run(root, "full-N50-s2", "full", 50, 2, [0, 1] * 300, 70.7)
# Never a success.
write_run(root, "none-N50-s1", "none", 50, 1, [0] * 600, 20.0)
# Still training: no evaluation.json, not counted.
write_run(root, "sfa-N50-s1", "sfa", 50, 1, [1] * 600, 99.0, evaluated=False)

r = run(root)
assert r.returncode == 0, r.stderr
out = r.stdout
assert "3 evaluated target runs" in out, out
assert "| full-N50-s1 | 226 | 241 | 79.8 | 74.3 |" in out, out
assert "| full-N50-s2 | 50 | - | 50.0 | 70.7 |" in out, out
assert "| none-N50-s1 | - | - | 0.0 | 20.0 |" in out, out
assert "sfa-N50-s1" not in out, out
# The cells: none before full (the modes' order), means over the seeds that reached the level.
assert "| 50 | full | 2 | 138 | 241 (1 of 2 seeds) | 64.9 | 72.5 |" in out, out
assert "| 50 | none | 1 | not reached (0 of 1) | not reached (0 of 1) | 0.0 | 20.0 |" in out, out
assert out.index("| 50 | none |") < out.index("| 50 | full |"), out
# A window of 10: 50 % at episode 206, 80 % at 209 for the first run.
r = run(root, "--window", "10")
assert r.returncode == 0 and "| full-N50-s1 | 206 | 209 |" in r.stdout, r.stdout + r.stderr

# Refusals: no targets/ directory, no evaluated run, a bad window; each names what is wrong.
empty = os.path.join(scratch, "empty")
os.makedirs(empty)
r = run(empty)
assert r.returncode != 0 and "targets is missing" in r.stderr, r.stderr
os.makedirs(os.path.join(empty, "targets", "pca-N20-s1"))
r = run(empty)
assert r.returncode != 0 and "holds no evaluated run" in r.stderr, r.stderr
bad = os.path.join(scratch, "bad")
write_run(bad, "pca-N50-s1", "pca", 50, 1, [1] * 60, 50.0)
with open(os.path.join(bad, "targets", "pca-N50-s1", "episodes.csv"), "a") as f:
    f.write("61,0,maybe,200\n")
r = run(bad)
assert r.returncode != 0 and "pca-N50-s1: not a finished target run's files" in r.stderr \
    and "Traceback" not in r.stderr, r.stderr
r = run(root, "--window", "0")
assert r.returncode != 0 and "--window 0" in r.stderr, r.stderr
print("learning_speed.py: every check passed")
