#!/usr/bin/env python3
"""Files with bytes past their declared end are refused from the command line: a projection
blob (`features apply --projection`), an input array (`features apply --input`) and a frames
array (`net forward --frames`), each with one and with 100 junk bytes appended. Every refusal
exits 1, names the file and says what is wrong; the unmodified files are accepted (control).

    trailing_bytes_cli.py SLOWFEAT PROJECTION.sfb X.npy WEIGHTS_DIR FRAMES.npy WORKDIR
"""
import os
import shutil
import subprocess
import sys

SLOWFEAT, PROJECTION, X, WEIGHTS, FRAMES, WORK = sys.argv[1:7]
shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
failures = []


def run(args):
    r = subprocess.run([SLOWFEAT] + args, capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def with_junk(path, extra):
    out = os.path.join(WORK, f"{extra}_{os.path.basename(path)}")
    with open(path, "rb") as f, open(out, "wb") as g:
        g.write(f.read() + bytes((7 * i + 1) & 0xFF for i in range(extra)))
    return out


def apply_args(projection, x, out):
    return ["features", "apply", "--projection", projection, "--input", x, "--out", os.path.join(WORK, out)]


def forward_args(frames, out):
    return ["net", "forward", "--weights", WEIGHTS, "--frames", frames, "--out", os.path.join(WORK, out)]


for args in (apply_args(PROJECTION, X, "ok.npy"), forward_args(FRAMES, "ok_q.npy")):
    status, text = run(args)
    if status != 0:
        failures.append(f"control slowfeat {' '.join(args)} failed ({status}): {text.strip()}")

for extra in (1, 100):
    cases = [
        (apply_args(with_junk(PROJECTION, extra), X, "p.npy"), "after the announced end"),
        (apply_args(PROJECTION, with_junk(X, extra), "x.npy"), f"{extra} bytes after the end of the data"),
        (forward_args(with_junk(FRAMES, extra), "f.npy"), f"{extra} bytes after the end of the data"),
    ]
    for args, needle in cases:
        status, text = run(args)
        bad_file = next(a for a in args if os.path.basename(a).startswith(f"{extra}_"))
        out = args[-1]
        if status != 1 or needle not in text or bad_file not in text or os.path.exists(out):
            failures.append(f"slowfeat {' '.join(args)}\n  exit {status} (want 1), want '{needle}' and the file "
                            f"named, no output written\n  got: {text.strip()}")

if failures:
    sys.exit("\n".join(failures))
print("trailing bytes: 6 refusals, each naming its file; 2 controls accepted")
