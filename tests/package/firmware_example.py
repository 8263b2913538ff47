#!/usr/bin/env python3
"""examples/firmware built and run as its README tells a user: a policy exported by the host
`slowfeat export`, the example configured against the installed package alone (find_package),
the image run under QEMU on one camera frame. The board's Q-values and greedy action must be
the host int8 runner's (`slowfeat quant forward`) on the same frame; without frame.bin the
image must exit 2 naming it.

  firmware_example.py HOST_SLOWFEAT TOOLCHAIN_FILE PREFIX EXAMPLE_DIR WEIGHTS FRAMES_NPY WORK_DIR
"""
import os
import re
import shutil
import subprocess
import sys

import numpy as np

slowfeat, toolchain, prefix, example, weights, frames_npy, work = sys.argv[1:8]
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
qemu_run = os.path.join(root, "toolchain", "qemu-run.sh")
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)


def run(cmd, cwd=None):
    r = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return r.returncode, r.stdout


def must(cmd, what, cwd=None):
    status, out = run(cmd, cwd)
    if status != 0:
        sys.exit(f"FAIL: {what} (exit {status}):\n{out[-3000:]}")
    return out


policy = os.path.join(work, "policy")
must([slowfeat, "export", weights, "--quantize", "int8", "--calibration", frames_npy, "--out", policy], "slowfeat export")
frames = np.load(frames_npy)
frame = frames[1:2]  # one camera frame, HWC uint8
np.save(os.path.join(work, "frame.npy"), frame)
board = os.path.join(work, "board")
os.makedirs(board)
frame[0].tofile(os.path.join(board, "frame.bin"))
must([slowfeat, "quant", "forward", "--model", os.path.join(policy, "policy.sfb"), "--frames",
      os.path.join(work, "frame.npy"), "--out", os.path.join(work, "q.npy")], "slowfeat quant forward")
host_q = np.load(os.path.join(work, "q.npy"))[0]

build = os.path.join(work, "build")
must(["cmake", "-S", example, "-B", build, "-DCMAKE_TOOLCHAIN_FILE=" + toolchain, "-DCMAKE_FIND_ROOT_PATH=" + prefix,
      "-DSLOWFEAT_POLICY_DIR=" + policy, "-DCMAKE_BUILD_TYPE=Release"], "configuring examples/firmware")
must(["cmake", "--build", build], "building examples/firmware")
image = os.path.join(build, "run_policy.elf")
out = must([qemu_run, image], "running run_policy.elf", cwd=board)
print(out, end="")
q = {int(a): float(v) for a, v in re.findall(r"q\[(\d+)\] = (-?[0-9.]+)", out)}
action = re.search(r"action = (\d+)", out)
failures = []
if sorted(q) != list(range(len(host_q))):
    failures.append(f"the board printed Q-values for actions {sorted(q)}, the policy has {len(host_q)}")
else:
    worst = max(abs(q[a] - float(host_q[a])) for a in q)
    if worst > 1e-4:  # printed with 4 decimals
        failures.append(f"board Q-values differ from the host int8 runner's by {worst:.6f}: {q} vs {host_q.tolist()}")
if action is None or int(action.group(1)) != int(np.argmax(host_q)):
    failures.append(f"board action {action.group(1) if action else None}, host {int(np.argmax(host_q))}")

empty = os.path.join(work, "no_frame")
os.makedirs(empty)
status, out = run([qemu_run, image], cwd=empty)
if status != 2 or "frame.bin" not in out:
    failures.append(f"without frame.bin: exit {status}, expected 2 naming frame.bin:\n{out}")
if failures:
    sys.exit("FAIL: " + "\nFAIL: ".join(failures))
print(f"firmware example: {len(q)} Q-values and action {int(action.group(1))} equal to the host's: ok")
