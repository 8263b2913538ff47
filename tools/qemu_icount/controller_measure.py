#!/usr/bin/python3
"""Runs the controller image (firmware_core/targets/mps2_an500/controller_main.cpp) on a frame
stream under QEMU with the instruction-count plugin and writes what the budget check needs.

    tools/qemu_icount/controller_measure.py IMAGE.elf --stream DIR --out RUN_DIR [--plugin-dir D]

RUN_DIR receives outputs.bin (the image's per-frame record, for the bit-exact comparison with
`slowfeat quant forward --raw`), log.txt (what the image printed), regions.json (every marked
region) and measured.txt, "key value" lines for tools/budget.sh --measured:

  instructions_per_inference       max over frames of one int8 forward (all layers, frame load)
  instructions_per_learning_step   max over the steps that ran a head gradient step (IncSFA
                                   update + transition store + batch features + head fwd/bwd + Adam)
  instructions_per_env_step        max over the steps without one (IncSFA update + store)
  inference_arena_bytes, learner_arena_high_water_bytes, stack_high_water_bytes  (printed by the image)
  ram_static_bytes                 .data + .bss of the image
  ram_total_bytes                  ram_static_bytes + stack_high_water_bytes

Instructions are QEMU's executed guest instructions; at 600 MHz one instruction per cycle is an
approximation (the M7 dual-issues some pairs and stalls on memory), stated as such.
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import icount  # noqa: E402

INFERENCE_REGIONS = {"source.conv1", "source.conv2", "source.conv3", "source.fc1", "projection", "conv1", "conv2",
                     "conv3", "fc1", "head", "inference_tail"}


def section_sizes(image):
    out = subprocess.run(["arm-none-eabi-size", "-A", image], check=True, capture_output=True, text=True).stdout
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith("."):
            sizes[parts[0]] = int(parts[1])
    return sizes


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("image")
    ap.add_argument("--stream", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--plugin-dir", default=None)
    ap.add_argument("--timeout", type=float, default=600)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    outputs = os.path.join(args.out, "outputs.bin")
    if os.path.exists(outputs):
        os.unlink(outputs)
    proc, text, pairs, total = icount.run(args.image, [args.stream, outputs], args.plugin_dir or args.out, args.timeout)
    with open(os.path.join(args.out, "log.txt"), "w") as f:
        f.write("".join(l + "\n" for l in text.splitlines() if not l.startswith("@@mark ")))
    if proc.returncode != 0:
        sys.stdout.write(text[-3000:])
        raise SystemExit(f"controller_measure.py: the image exited with status {proc.returncode}")
    # Per frame: the inference regions between two "io" marks; then one learning region.
    inference, learn_grad, learn_env, current = [], [], [], 0
    layers = {}
    in_frame = False
    for label, n in pairs:
        if label in INFERENCE_REGIONS:
            current += n
            in_frame = True
            layers.setdefault(label, []).append(n)
        elif label in ("learn_step", "learn_step_grad"):
            if in_frame:
                inference.append(current)
            current, in_frame = 0, False
            (learn_grad if label == "learn_step_grad" else learn_env).append(n)
    if not inference:
        raise SystemExit("controller_measure.py: no inference regions were marked (image not built with marks?)")
    printed = {}
    for line in text.splitlines():
        if line.startswith("budget: "):
            key, value = line[len("budget: "):].split()
            printed[key] = int(value)
    sizes = section_sizes(args.image)
    ram_static = sizes.get(".data", 0) + sizes.get(".bss", 0)
    m = {
        "instructions_per_inference": max(inference),
        "instructions_per_inference_mean": round(sum(inference) / len(inference)),
        "instructions_per_learning_step": max(learn_grad) if learn_grad else 0,
        "instructions_per_learning_step_mean": round(sum(learn_grad) / len(learn_grad)) if learn_grad else 0,
        "instructions_per_env_step": max(learn_env) if learn_env else 0,
        "ram_static_bytes": ram_static,
        "frames": len(inference),
        "learning_steps": len(learn_grad),
    }
    m.update(printed)
    if "stack_high_water_bytes" in printed:
        m["ram_total_bytes"] = ram_static + printed["stack_high_water_bytes"]
    with open(os.path.join(args.out, "measured.txt"), "w") as f:
        for k, v in m.items():
            f.write(f"{k} {v}\n")
    with open(os.path.join(args.out, "regions.json"), "w") as f:
        json.dump({"layers_mean": {k: sum(v) / len(v) for k, v in layers.items()}, "measured": m, "total": total}, f,
                  indent=1)
    print(f"{os.path.basename(args.image)}: {m['frames']} frames, {m['learning_steps']} head gradient steps")
    for label, ns in layers.items():
        print(f"  {label:16s} {sum(ns) / len(ns):12.0f} instructions (mean)")
    ms = lambda n: n / 600e3  # noqa: E731  (instructions ~ cycles at 600 MHz: an approximation)
    print(f"  inference      max {m['instructions_per_inference']:10d}  ~{ms(m['instructions_per_inference']):.2f} ms @600 MHz")
    print(f"  learning step  max {m['instructions_per_learning_step']:10d}  ~{ms(m['instructions_per_learning_step']):.2f} ms"
          f" (env step without gradient step: max {m['instructions_per_env_step']})")
    for k in ("inference_arena_bytes", "learner_arena_high_water_bytes", "stack_high_water_bytes", "ram_static_bytes",
              "ram_total_bytes"):
        if k in m:
            print(f"  {k:32s} {m[k]}")


if __name__ == "__main__":
    main()
