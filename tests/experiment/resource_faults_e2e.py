#!/usr/bin/env python3
"""Resource faults: a full disk and an unwritable run directory give a clear error (naming the
path and the errno), a non-zero exit status, and nothing that claims completion
(train_summary.json, evaluation.json, report.md) nor a temporary file left behind.

- File-size limit (RLIMIT_FSIZE, as a quota'd batch system sets it; works unprivileged
  anywhere): `slowfeat train` fails on its first resume state with EFBIG, then the same
  command without the limit resumes and completes; `slowfeat evaluate` fails on its first
  result file; `slowfeat run` fails its first job, skips the rest and writes no report.
- A full disk for real (ENOSPC): a 2 MiB tmpfs mounted in a private user + mount namespace
  (`unshare -rm`), when the machine allows one; skipped with a note otherwise.
- An unwritable directory: --out below a regular file (ENOTDIR, even for root); a directory
  the user may not write (EACCES): as root (CI runs as root in a container, where chmod does
  not stop root) the program runs as `nobody` through setpriv, otherwise after chmod 0555.

    resource_faults_e2e.py SLOWFEAT WORKDIR
"""
import os
import re
import resource
import shutil
import signal
import subprocess
import sys

from e2e_support import tiny_train

SLOWFEAT, WORK = sys.argv[1], sys.argv[2]
TRAIN = tiny_train(3, 1, 1, 3)
TINY_PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "experiment", "tiny_profile.json")
COMPLETE = {"train_summary.json", "evaluation.json", "report.md"}


def check(cond, msg):
    if not cond:
        sys.exit("FAIL: " + msg)


def run(args, fsize=None, prefix=()):
    def limit():
        # SIGXFSZ at its default would kill the program before it can say anything; slowfeat
        # ignores it itself (main.cpp), so the default disposition is kept here on purpose.
        signal.signal(signal.SIGXFSZ, signal.SIG_DFL)
        resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    return subprocess.run(list(prefix) + [SLOWFEAT] + args, capture_output=True, text=True,
                          preexec_fn=limit if fsize is not None else None)


def files_of(d):
    return {os.path.relpath(os.path.join(dp, f), d) for dp, _, fs in os.walk(d) for f in fs}


def expect_failure(r, what, *needles):
    text = r.stdout + r.stderr
    check(r.returncode == 1, f"{what}: exit status {r.returncode}, want 1: {text[-1500:]}")
    for n in needles:
        check(re.search(n, text), f"{what}: no '{n}' in the error: {text[-1500:]}")


def nothing_complete(d, what, complete=COMPLETE):
    fs = files_of(d) if os.path.isdir(d) else set()
    claimed = sorted(f for f in fs if os.path.basename(f) in complete)
    check(not claimed, f"{what}: a failed command left {claimed}")
    tmp = sorted(f for f in fs if ".tmp-" in f)
    check(not tmp, f"{what}: temporary files left: {tmp}")


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)

# 1. File-size limit: train fails on the first resume state (~25 MB) after its first checkpoint.
d = os.path.join(WORK, "fsize")
r = run(TRAIN + ["--out", d], fsize=4 << 20)
expect_failure(r, "train past the file-size limit",
               r"slowfeat: error: cannot write '" + re.escape(d) + r"/state/resume-000001\.sfb': File too large \[EFBIG\]")
nothing_complete(d, "train past the file-size limit")
check(os.path.exists(os.path.join(d, "checkpoints", "episode-000001.sfb")), "the checkpoint before the fault is gone")
r = run(TRAIN + ["--out", d])
check(r.returncode == 0 and os.path.exists(os.path.join(d, "train_summary.json")),
      "the same command without the limit does not complete: " + r.stdout + r.stderr)
# evaluate: fails on its first result file; nothing claims an evaluation.
r = run(["evaluate", d, "--validation-results", "1", "--test-results", "1", "--no-plot"], fsize=64)
expect_failure(r, "evaluate past the file-size limit", r"slowfeat: error: cannot write '" + re.escape(d) + r"/\S+': File too large \[EFBIG\]")
nothing_complete(d, "evaluate past the file-size limit", {"evaluation.json"})
# run: the first job fails, what depends on it is skipped, no report.
root = os.path.join(WORK, "fsize-run")
r = run(["run", "--profile", "quick", "--config", TINY_PROFILE, "--jobs", "2", "--set", "grid.modes=none", "--out", root],
        fsize=4 << 20)
check(r.returncode != 0, "slowfeat run past the file-size limit exited 0")
check(re.search(r"train-source: exit status 1: slowfeat: error: cannot write '\S+': File too large \[EFBIG\]", r.stderr),
      "the failed job's cause is not reported: " + r.stderr[-1500:])
nothing_complete(root, "slowfeat run past the file-size limit")

# 2. A real full disk, where a private tmpfs can be mounted.
probe = subprocess.run(["unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=2m none '{WORK}'"], capture_output=True)
if probe.returncode == 0:
    mnt = os.path.join(WORK, "tmpfs")
    os.makedirs(mnt)
    script = (f"mount -t tmpfs -o size=2m none '{mnt}' || exit 90; \"$@\"; rc=$?; "
              f"find '{mnt}' -type f > '{WORK}/tmpfs-files.txt'; exit $rc")
    r = subprocess.run(["unshare", "-rm", "sh", "-c", script, "sh", SLOWFEAT] + TRAIN + ["--out", mnt + "/run"],
                       capture_output=True, text=True)
    expect_failure(r, "train on a full disk", r"slowfeat: error: cannot (write|append to) '" + re.escape(mnt) +
                   r"/run/\S+': No space left on device \[ENOSPC\]")
    left = [os.path.relpath(p, mnt + "/run") for p in open(os.path.join(WORK, "tmpfs-files.txt")).read().split()]
    check(not [f for f in left if os.path.basename(f) in COMPLETE or ".tmp-" in f], f"full disk: left {left}")
    print("full disk (tmpfs): ok")
else:
    print("full disk (tmpfs): skipped, this machine allows no private mount namespace "
          f"({probe.stderr.decode().strip()}); the file-size limit above covers the same paths")

# 3. Unwritable: below a regular file.
blocker = os.path.join(WORK, "a-file")
open(blocker, "w").write("not a directory\n")
r = run(TRAIN + ["--out", blocker + "/run"])
expect_failure(r, "train below a regular file", re.escape(blocker) + r"/run'?: .*Not a directory \[ENOTDIR\]")
check(open(blocker).read() == "not a directory\n", "the regular file was changed")
# A directory without write permission for the user.
locked = os.path.join(WORK, "locked")
os.makedirs(locked)
prefix = []
if os.geteuid() == 0:
    # Root writes anywhere; `nobody` (through setpriv) cannot write a root-owned 0755 directory.
    prefix = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]
    probe = subprocess.run(prefix + ["sh", "-c", f"'{SLOWFEAT}' --version && test -r '{d}/run.json'"], capture_output=True)
    if probe.returncode != 0:
        prefix = None
        print("unwritable directory as nobody: skipped, nobody cannot run the program or read the build tree here "
              f"({probe.stderr.decode().strip()[-200:]}); the ENOTDIR case above stands")
else:
    os.chmod(locked, 0o555)
if prefix is not None:
    r = run(TRAIN + ["--out", locked + "/run"], prefix=prefix)
    expect_failure(r, "train in an unwritable directory", re.escape(locked) + r"/run'?: .*Permission denied \[EACCES\]")
    check(os.listdir(locked) == [], f"something was created in the unwritable directory: {os.listdir(locked)}")
    # An existing run that is not writable (e.g. a finished run on a read-only share): evaluate.
    if not prefix:
        os.chmod(d, 0o555)
    r = run(["evaluate", d, "--validation-results", "1", "--test-results", "1", "--no-plot"], prefix=prefix)
    if not prefix:
        os.chmod(d, 0o755)
    expect_failure(r, "evaluate of an unwritable run", re.escape(d) + r"\S*'?: .*Permission denied \[EACCES\]")
    check("result 1/" not in r.stderr, "evaluate of an unwritable run computed results before it failed: " + r.stderr[-300:])
    nothing_complete(d, "evaluate of an unwritable run", {"evaluation.json"})
    print("unwritable directory: ok")
print("resource faults: ok")
