#!/usr/bin/env python3
"""Kill-safe files: a tiny `slowfeat train` killed with SIGKILL at KILLS random moments (the
delays drawn from a seeded generator), the same command re-run after every kill. After each
kill every file of the run directory must be whole (JSON parses, episodes.csv has whole rows,
every .sfb blob has its size and CRC) and anything half-written may only exist under a
temporary name; every re-run must resume from the newest state written before it; and the
finished run must equal an uninterrupted one bit for bit (checkpoints, configurations,
episodes.csv without its wall-clock column).

    kill_resume_e2e.py SLOWFEAT WORKDIR [KILLS]
"""
import csv
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time

from e2e_support import blob_ok, tiny_train

SLOWFEAT, WORK = sys.argv[1], sys.argv[2]
KILLS = int(sys.argv[3]) if len(sys.argv) > 3 else 20
EPISODES = 12
# The tiny settings (e2e_support.py): compact network, a small replay (a resume state
# is ~25 MB, so kills also land while one is being written and fsynced).
TRAIN = tiny_train(EPISODES, 3, 1, 5)
CSV_FIELDS = 12


def check(cond, msg):
    if not cond:
        sys.exit("FAIL: " + msg)


def read(path):
    with open(path, "rb") as f:
        return f.read()



def torn_files(d):
    """Files of the run directory that are not whole. Temporary files (".tmp-<pid>") are what a
    kill leaves behind by design: they are returned separately and must never carry a result's name."""
    torn, temporaries = [], []
    for dp, _, fs in os.walk(d):
        for f in fs:
            p = os.path.join(dp, f)
            rel = os.path.relpath(p, d)
            if ".tmp-" in f:
                check(re.search(r"\.tmp-\d+$", f), f"{rel}: a temporary file under an unexpected name")
                temporaries.append(rel)
                continue
            data = read(p)
            if f == ".lock":
                continue
            if f.endswith(".json"):
                try:
                    json.loads(data)
                except ValueError:
                    torn.append(rel)
            elif f.endswith(".sfb"):
                if not blob_ok(data):
                    torn.append(rel)
            elif f == "episodes.csv":
                text = data.decode()
                lines = text.split("\n")
                if not text.endswith("\n") or not lines[0].startswith("episode,"):
                    torn.append(rel)
                    continue
                for i, line in enumerate(lines[1:-1]):
                    cells = line.split(",")
                    if len(cells) != CSV_FIELDS or int(cells[0]) != i + 1:
                        torn.append(f"{rel} row {i + 1}")
                        break
                    [float(c) for c in cells]
            else:
                torn.append(rel + " (unknown file)")
    return torn, temporaries


def newest_state(d):
    states = [f for f in os.listdir(os.path.join(d, "state"))] if os.path.isdir(os.path.join(d, "state")) else []
    eps = [int(m.group(1)) for f in states for m in [re.fullmatch(r"resume-(\d{6})\.sfb", f)] if m]
    return max(eps, default=0)


def temporaries_in(d):
    for sub in ("state", "checkpoints"):
        try:
            if any(".tmp-" in f for f in os.listdir(os.path.join(d, sub))):
                return True
        except OSError:
            pass
    return False


def csv_rows(d):
    try:
        return read(os.path.join(d, "episodes.csv")).count(b"\n") - 1
    except OSError:
        return -1


def rows_without_wall(d):
    with open(os.path.join(d, "episodes.csv")) as f:
        return [r[:-1] for r in csv.reader(f)]


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
rng = random.Random(20261215)

# 1. The uninterrupted reference, timed: the kill delays are drawn over its duration.
ref = os.path.join(WORK, "ref")
t0 = time.time()
r = subprocess.run([SLOWFEAT] + TRAIN + ["--out", ref], capture_output=True, text=True)
ref_s = time.time() - t0
check(r.returncode == 0, "reference run failed: " + r.stdout + r.stderr)
print(f"uninterrupted run: {ref_s:.2f} s")

# 2. Kill, check, re-run; repeat.
d = os.path.join(WORK, "killed")
resumed, progress = 0, []
for attempt in range(KILLS):
    before = newest_state(d) if os.path.isdir(d) else 0
    log_path = os.path.join(WORK, f"attempt-{attempt:02d}.log")
    with open(log_path, "w") as log:
        p = subprocess.Popen([SLOWFEAT] + TRAIN + ["--out", d], stdout=log, stderr=subprocess.STDOUT)
        # Four kinds of kill point, drawn from the seeded generator: during start-up (settings,
        # sets, the ~25 MB state read back, the log truncated); after an episode's row, while
        # its checkpoint or state is being written (a temporary file exists); just after the
        # row (0-50 ms); anywhere in the episode after it.
        kind = rng.random()
        if kind < 0.4:
            time.sleep(rng.uniform(0.0, 0.5))
        else:
            rows = csv_rows(d)
            while p.poll() is None and csv_rows(d) <= rows:
                time.sleep(0.002)
            if kind < 0.55:  # while a checkpoint or state is being written (a temporary exists)
                while p.poll() is None and not temporaries_in(d):
                    time.sleep(0.0005)
            else:
                time.sleep(rng.uniform(0.0, 0.05) if kind < 0.75 else rng.uniform(0.0, ref_s / EPISODES))
        p.send_signal(signal.SIGKILL)
        p.wait()
    out = read(log_path).decode(errors="replace")
    check(p.returncode in (-signal.SIGKILL, 0), f"attempt {attempt}: exit status {p.returncode}: {out}")
    m = re.search(r"resuming \S+ from episode (\d+)", out)
    if m:
        resumed += 1
        check(int(m.group(1)) == before, f"attempt {attempt}: resumed from episode {m.group(1)}, newest state was {before}")
    torn, temporaries = torn_files(d)
    check(not torn, f"attempt {attempt}: torn files after SIGKILL: {torn}")
    progress.append((newest_state(d), len(temporaries)))
print(f"{KILLS} kills: newest state after each (episode, temporaries left): {progress}; {resumed} runs resumed")
check(resumed >= 3, f"only {resumed} of {KILLS} re-runs resumed: the kill delays do not exercise resuming")
print(f"{sum(1 for _, t in progress if t)} kills landed during a write (left a temporary file)")

# 3. The same command once more, to the end, equals the uninterrupted run.
before = newest_state(d)
finished = os.path.exists(os.path.join(d, "train_summary.json"))
r = subprocess.run([SLOWFEAT] + TRAIN + ["--out", d], capture_output=True, text=True)
check(r.returncode == 0, "final run failed: " + r.stdout + r.stderr)
# (Killed after train_summary.json but before its states were removed: the run is complete
# and the re-run only removes them.)
check(("is complete" in r.stdout) if finished else (before == 0 or f"from episode {before} " in r.stdout),
      f"the final run did not resume from episode {before}: {r.stdout}")
torn, temporaries = torn_files(d)
check(not torn and not temporaries, f"after completion: torn {torn}, temporaries {temporaries}")
ckpts = sorted(os.listdir(os.path.join(ref, "checkpoints")))
check(ckpts == sorted(os.listdir(os.path.join(d, "checkpoints"))), "checkpoint lists differ")
for c in ckpts:
    check(read(os.path.join(ref, "checkpoints", c)) == read(os.path.join(d, "checkpoints", c)), f"{c} differs")
for c in os.listdir(os.path.join(ref, "configs")):
    check(read(os.path.join(ref, "configs", c)) == read(os.path.join(d, "configs", c)), f"configs/{c} differs")
check(rows_without_wall(ref) == rows_without_wall(d), "episodes.csv differs (wall_s column excluded)")
check(os.listdir(os.path.join(d, "state")) == [], "resume states left after completion")
print("kill and resume: ok")
