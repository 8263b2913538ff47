#!/usr/bin/python3
"""Counts the instructions a firmware image executes on the emulated Cortex-M7, region by
region, with the TCG plugin in icount_plugin.c (built here with the host C compiler when
missing or stale).

    tools/qemu_icount/icount.py IMAGE.elf [--arg A ...] [--json OUT.json] [--raw]

The image marks regions with sf_icount_mark(label) (targets/mps2_an500/icount.h) and is
expected to enable marking when its command line contains "--icount" (passed here). Output:
per label, the number of regions, mean / min / max / total instructions, and the implied time
at 600 MHz taking one instruction per cycle (an approximation: QEMU has no cycle model; a real
M7 dual-issues some pairs and stalls on others).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
PLUGIN_SRC = os.path.join(HERE, "icount_plugin.c")
MHZ = 600.0


def build_plugin(out_dir):
    so = os.path.join(out_dir, "icount_plugin.so")
    if not os.path.exists(so) or os.path.getmtime(so) < os.path.getmtime(PLUGIN_SRC):
        cc = os.environ.get("HOST_CC", "cc")
        tmp = so + ".tmp"
        subprocess.run([cc, "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-Wall", "-Werror", PLUGIN_SRC, "-o", tmp],
                       check=True)
        os.replace(tmp, so)
    return so


def symbol(image, name):
    out = subprocess.run(["arm-none-eabi-nm", image], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16)
    raise SystemExit(f"icount.py: '{image}' has no symbol {name} (not built with icount.cpp?)")


def run(image, args, plugin_dir, timeout):
    plugin = build_plugin(plugin_dir)
    mark, resume = symbol(image, "sf_icount_mark"), symbol(image, "sf_icount_resume")
    with tempfile.NamedTemporaryFile(prefix="icount-", suffix=".txt", delete=False) as f:
        counts_path = f.name
    semi = "enable=on,target=native,arg=" + os.path.basename(image)
    for a in list(args) + ["--icount"]:
        if "," in a:
            raise SystemExit(f"icount.py: semihosting arguments cannot contain ',' ({a!r})")
        semi += ",arg=" + a
    cmd = ["qemu-system-arm", "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial", "null",
           "-semihosting-config", semi, "-kernel", image,
           "-plugin", f"{plugin},mark={hex(mark)},resume={hex(resume)},out={counts_path}"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    with open(counts_path) as f:
        lines = f.read().split()
    os.unlink(counts_path)
    total = None
    counts = []
    it = iter(lines)
    for tok in it:
        if tok == "total":
            total = int(next(it))
        else:
            counts.append(int(tok))
    # QEMU sends the semihosting console to stderr (stdout carries the monitor, here none).
    text = proc.stdout + proc.stderr
    labels = [l[len("@@mark "):] for l in text.splitlines() if l.startswith("@@mark ")]
    if len(labels) != len(counts):
        raise SystemExit(f"icount.py: {len(labels)} marks printed but {len(counts)} counted "
                         f"(exit {proc.returncode}); stderr: {proc.stderr[-500:]}")
    return proc, text, list(zip(labels, counts)), total


def summarise(pairs):
    table = {}
    order = []
    for label, n in pairs:
        if label not in table:
            table[label] = []
            order.append(label)
        table[label].append(n)
    return [(l, table[l]) for l in order]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("image")
    ap.add_argument("--arg", action="append", default=[], help="semihosting argument for the image (repeatable)")
    ap.add_argument("--json", help="write the per-label statistics here")
    ap.add_argument("--raw", action="store_true", help="print every region in order")
    ap.add_argument("--plugin-dir", default=None, help="where to build the plugin (default: next to the image)")
    ap.add_argument("--timeout", type=float, default=600)
    args = ap.parse_args()
    proc, text, pairs, total = run(args.image, args.arg, args.plugin_dir or os.path.dirname(os.path.abspath(args.image)),
                             args.timeout)
    sys.stdout.write("".join(l + "\n" for l in text.splitlines() if not l.startswith("@@mark ")))
    if args.raw:
        for label, n in pairs:
            print(f"  {label:32s} {n:12d}")
    rows = summarise(pairs)
    print(f"{'region':32s} {'n':>5s} {'mean instr':>12s} {'min':>12s} {'max':>12s} {'ms @600MHz':>11s}")
    stats = {}
    for label, ns in rows:
        mean = sum(ns) / len(ns)
        stats[label] = {"n": len(ns), "mean": mean, "min": min(ns), "max": max(ns), "total": sum(ns)}
        print(f"{label:32s} {len(ns):5d} {mean:12.0f} {min(ns):12d} {max(ns):12d} {max(ns) / MHZ / 1e3:11.3f}")
    print(f"total instructions {total} (exit status {proc.returncode})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"regions": stats, "total": total, "exit": proc.returncode}, f, indent=1)
    sys.exit(proc.returncode)


if __name__ == "__main__":
    main()
