#!/usr/bin/env python3
"""Copies the small result files of a `slowfeat run` root into DEST, the layout a campaign
commits (results/paper/) and a later session continues from (docs/experiment.md, "A campaign
over sessions"): `slowfeat run --out DEST` on a fresh clone skips every job kept here, re-runs
collect (the dataset is regenerated from the source to its recorded CRCs) and the jobs that
were not finished. The report of record is made in DEST itself from what is kept (collect,
analyze, report: results/paper/README.md), so that every number in it comes from the committed files.

Kept, per directory:
  ROOT/run.json, ROOT/settings/*.json                the profile and its resolved settings
  collect/{run.json,collect.json}                    the dataset's recipe and array CRCs
  features/M/{run.json,fit.json,projection.sfb,       a finished fit (features.npy: the dataset
             mean.npy,matrix.npy,values.npy,          projected, read by the correlations)
             features.npy}
  source/{run.json,episodes.csv,train_summary.json,  a source the root trained, once evaluated,
          evaluation.json,evaluation/*,               with its best checkpoint (collect and the
          <best checkpoint>}                          transfer read it)
  targets/X/{run.json,episodes.csv,                  a target run once its evaluation finished
             train_summary.json,evaluation.json,      (a run still training or not evaluated is
             evaluation/*}                            left out: it re-runs from the start)
Never kept: checkpoints, resume states, the dataset's arrays, job markers, logs, the plan,
configuration sets (regenerated from the seeds), locks.

    /usr/bin/python3 tools/results/keep_results.py ROOT DEST
"""
import argparse
import glob
import json
import os
import shutil
import sys

RUN_FILES = ["run.json", "episodes.csv", "train_summary.json", "evaluation.json"]
FIT_FILES = ["run.json", "fit.json", "projection.sfb", "mean.npy", "matrix.npy", "values.npy", "features.npy"]


def fail(msg):
    sys.exit("keep_results.py: " + msg)


class Copier:
    def __init__(self, root, dest):
        self.root, self.dest = root, dest
        self.copied = self.unchanged = 0

    def copy(self, rel):
        src, dst = os.path.join(self.root, rel), os.path.join(self.dest, rel)
        if not os.path.isfile(src):
            fail(f"{src} is missing")
        if os.path.isfile(dst) and open(src, "rb").read() == open(dst, "rb").read():
            self.unchanged += 1
            return
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        tmp = f"{dst}.tmp-{os.getpid()}"
        shutil.copyfile(src, tmp)
        os.replace(tmp, dst)  # a reader never sees half a file
        self.copied += 1

    def copy_present(self, rel_dir, names):
        for n in names:
            if os.path.isfile(os.path.join(self.root, rel_dir, n)):
                self.copy(os.path.join(rel_dir, n))

    def copy_evaluation(self, rel_dir):
        for f in sorted(glob.glob(os.path.join(self.root, rel_dir, "evaluation", "*"))):
            if f.endswith((".json", ".csv", ".png")):
                self.copy(os.path.relpath(f, self.root))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("root", help="the run root (slowfeat run --out ROOT)")
    ap.add_argument("dest", help="where the kept files go (e.g. results/paper)")
    a = ap.parse_args()
    root, dest = os.path.abspath(a.root), os.path.abspath(a.dest)
    if not os.path.isfile(os.path.join(root, "run.json")):
        fail(f"{root} is not a run root (no run.json)")
    manifest = json.load(open(os.path.join(root, "run.json")))
    if manifest.get("stage") != "experiment":
        fail(f"{root}/run.json is a '{manifest.get('stage')}' manifest, not a run root's ('experiment')")
    if os.path.commonpath([root, dest]) == root:
        fail(f"{dest} lies inside the root {root}")
    c = Copier(root, dest)
    c.copy("run.json")
    for f in sorted(glob.glob(os.path.join(root, "settings", "*.json"))):
        c.copy(os.path.relpath(f, root))
    if os.path.isfile(os.path.join(root, "collect", "collect.json")):
        c.copy_present("collect", ["run.json", "collect.json"])
    fits = 0
    for d in sorted(glob.glob(os.path.join(root, "features", "*"))):
        rel = os.path.relpath(d, root)
        if os.path.isfile(os.path.join(d, "fit.json")) and os.path.isfile(os.path.join(d, "projection.sfb")):
            c.copy_present(rel, FIT_FILES)
            fits += 1
    src = os.path.join(root, "source")
    if os.path.isfile(os.path.join(src, "evaluation.json")):
        c.copy_present("source", RUN_FILES)
        c.copy_evaluation("source")
        c.copy(os.path.join("source", json.load(open(os.path.join(src, "evaluation.json")))["best_checkpoint"]))
    kept, left = [], []
    for d in sorted(glob.glob(os.path.join(root, "targets", "*"))):
        rel = os.path.relpath(d, root)
        if os.path.isfile(os.path.join(d, "evaluation.json")) and os.path.isfile(os.path.join(d, "train_summary.json")):
            c.copy_present(rel, RUN_FILES)
            c.copy_evaluation(rel)
            kept.append(os.path.basename(d))
        else:
            left.append(os.path.basename(d))
    print(f"keep_results.py: {root} -> {dest}: {len(kept)} finished target runs, {fits} fits; "
          f"{c.copied} files copied, {c.unchanged} unchanged")
    if left:
        print(f"  not finished (not kept): {', '.join(left)}")


if __name__ == "__main__":
    main()
