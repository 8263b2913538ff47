#!/usr/bin/python3
"""The hardware-in-the-loop check (CTest firmware.controller.hil.matches_host): the controller
image under QEMU, driven by `slowfeat hil`, must compute what the host computes.

    tools/qemu_icount/hil_check.py --slowfeat PROGRAM --image HIL.elf --source POLICY.sfb --out DIR

1. `slowfeat hil` runs EPISODES episodes (it checks every action against its own agent, and
   exits 1 when one differs);
2. `slowfeat train --transfer controller` runs the same episodes, seed and settings on the host
   alone: its final checkpoint must equal the board's policy byte for byte, and its per-episode
   steps and returns must equal the HIL run's;
3. the controls: a train run with another seed must differ (the comparison can fail), and the
   image refuses a --source other than the export it was built from (another calibration of
   the same weights, --weights);
4. DIR/measured.txt for tools/budget.sh: instructions per learning step (the "learn" region of
   steps with a head gradient step, i.e. IncSFA update + store + batch + Adam + acting),
   instructions per step (backbone + learning, max), stack high-water, RAM total.
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys

EPISODES = 3
COMMON = ["--task", "secondary", "--configs", "5", "--episodes", str(EPISODES),
          "--set", "controller.learning_starts=100", "--set", "controller.snapshot_every=50"]


def run(cmd):
    print("+", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(p.stdout[-3000:])
    sys.stderr.write(p.stderr[-3000:])
    return p.returncode


def episodes(path, cols):
    with open(path) as f:
        return [tuple(row[c] for c in cols) for row in csv.DictReader(f)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--slowfeat", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--weights", required=True, help="the float weights the image's export was made from")
    a = ap.parse_args()
    shutil.rmtree(a.out, ignore_errors=True)
    os.makedirs(a.out)
    hil, train, other = (os.path.join(a.out, d) for d in ("hil", "train", "train_other_seed"))
    failures = []
    if run([a.slowfeat, "hil", "--image", a.image, "--source", a.source, "--seed", "3", "--out", hil] + COMMON) != 0:
        failures.append("slowfeat hil: the board differs from the host (or failed), see above")
    for d, seed in ((train, "3"), (other, "4")):
        if run([a.slowfeat, "train", "--transfer", "controller", "--source", a.source, "--seed", seed, "--out", d,
                "--checkpoint-every", str(EPISODES)] + COMMON) != 0:
            failures.append(f"slowfeat train ({d}) failed")
    # Another quantisation of the same weights: the board must refuse it, naming both CRCs.
    other_export = os.path.join(a.out, "other_export")
    if run([a.slowfeat, "export", a.weights, "--quantize", "int8", "--seed", "3", "--out", other_export]) != 0:
        failures.append("slowfeat export for the control failed")
    else:
        p = subprocess.run([a.slowfeat, "hil", "--image", a.image, "--source", os.path.join(other_export, "policy.sfb"),
                            "--no-icount", "--out", os.path.join(a.out, "hil_other")] + COMMON, capture_output=True, text=True)
        if p.returncode != 1 or "runs another backbone" not in p.stderr:
            failures.append(f"control: hil with another backbone: exit {p.returncode}: {p.stderr.strip()[-500:]}")
    if failures:
        print("\n".join("FAIL: " + f for f in failures))
        return 1
    board = open(os.path.join(hil, "board_policy.sfb"), "rb").read()
    host = open(os.path.join(train, "checkpoints", f"episode-{EPISODES:06d}.sfb"), "rb").read()
    host_other = open(os.path.join(other, "checkpoints", f"episode-{EPISODES:06d}.sfb"), "rb").read()
    if board != host:
        failures.append("the board's final policy differs from the train run's final checkpoint")
    if board == host_other:
        failures.append("control: a train run with another seed gave the same policy (the comparison cannot fail)")
    cols = ["episode", "config", "steps", "return", "reached"]
    if episodes(os.path.join(hil, "episodes.csv"), cols) != episodes(os.path.join(train, "episodes.csv"), cols):
        failures.append("per-episode steps / returns of the HIL run differ from the train run's")
    j = json.load(open(os.path.join(hil, "hil.json")))
    if not j["identical"]:
        failures.append("hil.json: not identical: " + j["divergence"])
    if j["board"]["grad_steps"] == 0:
        failures.append("no head gradient step ran on the board: the check would not cover learning")
    ins = j.get("instructions")
    if not ins:
        failures.append("hil.json has no instruction counts (plugin missing?)")
    else:
        learn_grad = 0
        with open(os.path.join(hil, "steps.csv")) as f:
            for row in csv.DictReader(f):
                if row["trained"] == "1":
                    learn_grad = max(learn_grad, int(row["learn_instructions"]))
        stack = 0
        for line in open(os.path.join(hil, "qemu.log")):
            if line.startswith("budget: stack_high_water_bytes "):
                stack = int(line.split()[-1])
        sizes = subprocess.run(["arm-none-eabi-size", "-A", a.image], check=True, capture_output=True, text=True).stdout
        ram = sum(int(p[1]) for p in (l.split() for l in sizes.splitlines()) if len(p) >= 2 and p[0] in (".data", ".bss"))
        with open(os.path.join(a.out, "measured.txt"), "w") as f:
            f.write(f"instructions_per_learning_step {learn_grad}\n")
            f.write(f"instructions_per_step {int(ins['per_step']['max'])}\n")
            f.write(f"stack_high_water_bytes {stack}\n")
            f.write(f"ram_total_bytes {ram + stack}\n")
        print(open(os.path.join(a.out, "measured.txt")).read(), end="")
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print(f"hil check: the board's {j['steps']} actions, rewards and final policy equal the host's "
              f"({j['board']['grad_steps']} gradient steps); a run with another seed differs")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
