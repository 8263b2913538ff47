#!/usr/bin/env python3
"""Bad input to `slowfeat train` / `slowfeat evaluate`: every refusal names the problem, exits
non-zero (2 for usage errors) and leaves existing files untouched.

    cli_refusals.py SLOWFEAT WORKDIR
"""
import os
import shutil
import subprocess
import sys

SLOWFEAT, WORK = sys.argv[1], sys.argv[2]
shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
TINY = ["--episodes", "2", "--set", "network=compact", "--set", "dqn.replay_capacity=500",
        "--set", "evaluation.validation_configs=2", "--set", "evaluation.test_configs=2"]
failures = []


def expect(args, status, *needles):
    r = subprocess.run([SLOWFEAT] + args, capture_output=True, text=True)
    text = r.stdout + r.stderr
    if r.returncode != status or any(n not in text for n in needles):
        failures.append(f"slowfeat {' '.join(args)}\n  exit {r.returncode} (want {status}); want {needles}\n  got: {text.strip()}")


def snapshot(d):
    out = {}
    for dp, _, fs in os.walk(d):
        for f in fs:
            p = os.path.join(dp, f)
            if f != ".lock":
                out[p] = open(p, "rb").read()
    return out


run = os.path.join(WORK, "run")
r = subprocess.run([SLOWFEAT, "train", "--task", "primary", "--out", run] + TINY, capture_output=True, text=True)
if r.returncode != 0:
    sys.exit("setup run failed: " + r.stdout + r.stderr)
before = snapshot(run)

expect(["train", "--task", "tertiary", "--out", WORK + "/a"], 2, "task = 'tertiary' is not one of primary | secondary")
expect(["train", "--task", "primary", "--episodes", "0", "--out", WORK + "/a"], 2, "--episodes", "episodes = 0 is outside 1..")
expect(["train", "--task", "primary", "--episodes", "-5", "--out", WORK + "/a"], 2, "--episodes", "episodes must be an integer")
expect(["train", "--task", "primary", "--set", "network=huge", "--out", WORK + "/a"], 2, "network = 'huge' is not one of paper | compact")
expect(["train", "--task", "primary", "--set", "dqn.n_stpe=3", "--out", WORK + "/a"], 2, "unknown key 'dqn.n_stpe'")
expect(["train", "--task", "primary", "--threads", "3", "--out", WORK + "/a"], 2, "threads = 3 is outside 1..2")
expect(["train", "--task", "primary", "--configs", "5", "--fresh", "--out", WORK + "/a"], 2, "exclude each other")
expect(["train", "--task", "secondary", "--out", WORK + "/a"], 2, "--configs N", "required for the secondary task")
expect(["train", "--task", "primary"], 2, "--out RUN_DIR is required")
expect(["train", "--task", "primary", "--config", WORK + "/missing.json", "--out", WORK + "/a"], 1, "cannot open", "missing.json")
open(WORK + "/bad.json", "w").write("{not json")
expect(["train", "--task", "primary", "--config", WORK + "/bad.json", "--out", WORK + "/a"], 2, "bad.json: not valid JSON")
# Parse errors CLI11 finds (an unknown option, an extra argument, a missing required one, a
# value outside a checked range) are usage errors too: exit 2 with the program's prefix.
expect(["train", "--task", "primary", "--bogus", "--out", WORK + "/a"], 2, "slowfeat: error:", "--bogus")
expect(["evaluate", WORK + "/a", WORK + "/b"], 2, "slowfeat: error:", "argument was not expected")
expect(["features", "fit", "--method", "sfa"], 2, "slowfeat: error:", "required")
expect(["evaluate", "--policy", "scripted", "--task", "primary", "--epsilon", "3"], 2, "slowfeat: error:", "--epsilon")
expect(["nosuchcommand"], 2, "slowfeat: error: unknown command 'nosuchcommand'")
r = subprocess.run([SLOWFEAT, "train", "--help"], capture_output=True, text=True)
if r.returncode != 0 or "--task" not in r.stdout:
    failures.append(f"train --help: exit {r.returncode}, output {r.stdout[:200]}")
if os.path.exists(WORK + "/a"):
    failures.append("a refused command created its --out directory")
# An existing run with another configuration: refused, differing keys named, nothing touched.
expect(["train", "--task", "primary", "--out", run, "--seed", "9"] + TINY + ["--set", "dqn.double_dqn=false"], 1,
       "another configuration", "seed: 1 -> 9", "dqn.double_dqn: true -> false", "new --out directory")
# A directory that is not a run directory.
other = os.path.join(WORK, "notes")
os.makedirs(other)
open(os.path.join(other, "thesis.txt"), "w").write("precious")
expect(["train", "--task", "primary", "--out", other] + TINY, 1, "holds no run.json: refusing")
expect(["evaluate", "--policy", "scripted", "--task", "primary", "--out", other], 1, "holds no run.json: refusing")
if sorted(os.listdir(other)) != ["thesis.txt"]:
    failures.append("a refused evaluation wrote into someone else's directory: " + str(os.listdir(other)))
expect(["evaluate", WORK + "/nothing"], 1, "no run.json")
expect(["evaluate", "--policy", "genius", "--task", "primary"], 2, "unknown policy 'genius'")
expect(["evaluate", "--policy", "random"], 2, "--policy needs --task")
expect(["evaluate", run, "--policy", "random", "--task", "primary"], 2, "either RUN_DIR or --policy")
expect(["evaluate", "--policy", "random", "--task", "primary", "--configs", WORK + "/bad.json"], 1, "bad.json")
if snapshot(run) != before:
    failures.append("a refused command changed files of the existing run")
if open(os.path.join(other, "thesis.txt")).read() != "precious" or len(os.listdir(other)) != 1:
    failures.append("the foreign directory was touched")
if failures:
    sys.exit("FAIL:\n" + "\n".join(failures))
print("refusals: ok")
