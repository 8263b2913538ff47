#!/usr/bin/env python3
"""Determinism as a tested guarantee: `slowfeat run` on the tiny profile
(tests/data/experiment/tiny_profile.json) twice, with the same seed and thread counts, in the
same run-root path (files name their run root), must give bit-identical files: every file of
the run root, compared by SHA-256 after removing the fields that record wall-clock time and
nothing else (WALL_CLOCK below). Prints the number of files compared.

    determinism_e2e.py SLOWFEAT TINY_PROFILE WORKDIR
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys

SLOWFEAT, PROFILE, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
RUN = ["run", "--profile", "quick", "--config", PROFILE, "--jobs", "2"]

# What depends on the clock or the process, not on the computation:
#   logs/*.log                      progress lines with steps/s, ETA and durations;
#   .lock                           the pid of the last process that held the directory;
#   run.json: created_utc           when the directory was created;
#   episodes.csv: wall_s (column)   seconds since the run started, per episode;
#   train_summary.json: train_wall_s, env_steps_per_s   the run's duration and speed;
#   features/*/fit.json: fit_seconds                    how long the fit took;
#   jobs/*.done: the seconds after "done"               how long the job took (the ETA's sample).
SKIPPED_FILES = {".lock"}
SKIPPED_DIRS = {"logs"}
WALL_CLOCK_KEYS = {"run.json": ["created_utc"], "train_summary.json": ["train_wall_s", "env_steps_per_s"],
                   "fit.json": ["fit_seconds"]}


def check(cond, msg):
    if not cond:
        sys.exit("FAIL: " + msg)


def normalised(path):
    name = os.path.basename(path)
    data = open(path, "rb").read()
    if name in WALL_CLOCK_KEYS:
        j = json.loads(data)
        for k in WALL_CLOCK_KEYS[name]:
            check(k in j, f"{path}: no {k} (the exclusion list is stale)")
            del j[k]
        return json.dumps(j, sort_keys=True).encode()
    if name.endswith(".done") and os.path.basename(os.path.dirname(path)) == "jobs":
        check(data.startswith(b"done"), f"{path}: not a job marker")
        return b"done"
    if name == "episodes.csv":
        lines = data.decode().splitlines()
        check(lines[0].endswith(",wall_s"), f"{path}: the last column is not wall_s")
        return "\n".join(line.rsplit(",", 1)[0] for line in lines).encode()
    return data


def hashes(root):
    out = {}
    for dp, dirs, fs in os.walk(root):
        dirs[:] = [x for x in dirs if not (dp == root and x in SKIPPED_DIRS)]
        for f in fs:
            if f in SKIPPED_FILES:
                continue
            p = os.path.join(dp, f)
            out[os.path.relpath(p, root)] = hashlib.sha256(normalised(p)).hexdigest()
    return out


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
root = os.path.join(WORK, "run")
results = []
for attempt in ("a", "b"):
    r = subprocess.run([SLOWFEAT] + RUN + ["--out", root], capture_output=True, text=True)
    check(r.returncode == 0, f"run {attempt} failed:\n" + r.stdout[-3000:] + r.stderr[-3000:])
    results.append(hashes(root))
    os.rename(root, os.path.join(WORK, attempt))
a, b = results
check(a.keys() == b.keys(), f"the runs wrote different files: {sorted(set(a) ^ set(b))}")
diff = sorted(k for k in a if a[k] != b[k])
check(not diff, f"{len(diff)} of {len(a)} files differ between two identical runs: {diff}")
check(any(k.endswith(".sfb") for k in a) and "report.md" in a, "the comparison missed the results")
print(f"determinism: {len(a)} files identical across two runs")
