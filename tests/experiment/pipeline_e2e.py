#!/usr/bin/env python3
"""The whole pipeline on a tiny profile (tests/data/experiment/tiny_profile.json: compact
network, a few episodes, every mode, one N): `slowfeat run` end to end and its invariants;
the same run killed with SIGKILL during the grid and restarted gives identical results; the
frozen parts stay frozen; bad input is refused with a clear message.

    pipeline_e2e.py SLOWFEAT TINY_PROFILE WORKDIR
"""
import glob
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

SLOWFEAT, PROFILE, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
MODES = ["none", "full", "pca", "sfa", "incsfa", "controller"]


def check(cond, msg):
    if not cond:
        sys.exit("FAIL: " + msg)


def run(args, **kw):
    return subprocess.run([SLOWFEAT] + args, capture_output=True, text=True, **kw)


def digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def results_of(root):
    """Hashes of every file whose content must not depend on timing or interruption."""
    out = {}
    pats = ["source/checkpoints/*.sfb", "source/evaluation.json", "targets/*/checkpoints/*.sfb",
            "targets/*/evaluation.json", "targets/*/evaluation/episode-*.json", "collect/hidden.npy",
            "features/*/projection.sfb", "analysis/statistics.json", "analysis/heatmap_*.npy"]
    for p in pats:
        for f in glob.glob(os.path.join(root, p)):
            out[os.path.relpath(f, root)] = digest(f)
    # statistics.json names its run root: compare its numbers.
    path = os.path.join(root, "analysis", "statistics.json")
    if not os.path.exists(path):
        return out
    stats = json.load(open(path))
    out["analysis/statistics.json"] = hashlib.sha256(json.dumps(stats["transfer"], sort_keys=True).encode()).hexdigest()
    return out


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
RUN = ["run", "--profile", "quick", "--config", PROFILE, "--jobs", "2"]

# 1. Uninterrupted.
a = os.path.join(WORK, "a")
t0 = time.time()
r = run(RUN + ["--out", a])
check(r.returncode == 0, "run failed:\n" + r.stdout[-3000:] + r.stderr[-3000:])
check("all 20 jobs done" in r.stdout, "job count: " + r.stdout[-500:])
print(f"uninterrupted run: {time.time() - t0:.1f} s")
report = open(os.path.join(a, "report.md")).read()
for m in MODES:
    check(f"| {m} |" in report, f"report.md has no row for mode {m}")
check("p = 0.082" in report or "paper 0.082" in report or "0.082 (N = 50)" in report, "paper p-values missing")
pngs = glob.glob(os.path.join(a, "analysis", "fig_*.png"))
check(len(pngs) == 9, f"{len(pngs)} figures")
# One blocked and one free test episode of the source, drawn and animated, named in the report.
for kind in ("blocked", "free"):
    gif = os.path.join(a, "analysis", f"source_episode_{kind}.gif")
    check(os.path.exists(gif) and open(gif, "rb").read()[:6] == b"GIF89a", f"{gif} is not a GIF")
    check(f"A {kind} test configuration" in report and f"fig_source_episode_{kind}.png" in report,
          f"report.md does not show the source's {kind} episode")
for p in pngs + [os.path.join(a, "source", "evaluation", "learning_curve.png")]:
    data = open(p, "rb").read()
    check(data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 2000, f"{p} is not a PNG")
for ref in glob.glob(os.path.join(a, "**", "*.md"), recursive=True):
    for link in [l.split("](")[1].split(")")[0] for l in open(ref).read().splitlines() if "![" in l]:
        check(os.path.exists(os.path.join(os.path.dirname(ref), link)), f"{ref} links the missing figure {link}")
# SFA of the collected data: unit variance, decorrelated, slowness increasing.
lengths = np.load(os.path.join(a, "collect", "lengths.npy"))
y = np.load(os.path.join(a, "features", "sfa", "features.npy")).astype(np.float64)
check(np.allclose(y.mean(0), 0, atol=1e-3) and np.allclose(y.var(0, ddof=1), 1, atol=1e-2), "SFA outputs are not unit variance")
check(np.allclose(np.corrcoef(y.T), np.eye(y.shape[1]), atol=2e-2), "SFA outputs are not decorrelated")
deltas = []
starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
d = np.concatenate([np.diff(y[s:s + n], axis=0) for s, n in zip(starts, lengths) if n > 1])
deltas = (d ** 2).mean(0)
values = np.load(os.path.join(a, "features", "sfa", "values.npy"))
check(np.all(np.diff(values) >= -1e-9), f"SFA delta values not increasing: {values}")
check(np.all(np.diff(deltas) >= -1e-3 * deltas.max()), f"measured slowness not increasing: {deltas}")
an = json.load(open(os.path.join(a, "analysis", "analysis.json")))
for space, c in an["correlations"].items():
    for e in c["table"]:
        if "undefined" in e:
            check(e["feature"] == "joint 5", f"{space}: {e['feature']} undefined")
            continue
        check(0.0 <= e["max_abs_r"] <= 1.0 + 1e-12, f"{space} {e['feature']}: |r| = {e['max_abs_r']}")
        check(all(0.0 <= v <= 1.0 + 1e-12 for v in e["abs_sorted"]), f"{space} {e['feature']}: |r| outside [0, 1]")
check(len(an["runs"]) == len(MODES), f"{len(an['runs'])} transfer runs analysed")
# The dataset's decisions per tip cell: every decision in one cell (the tips are on the table).
visits = np.load(os.path.join(a, "analysis", an["heatmaps"]["files"]["tip"]["visits"]))
check(visits.shape == (an["heatmaps"]["grid"],) * 2 and visits.min() >= 0 and visits.sum() == len(y),
      f"tip visits {visits.shape}, sum {visits.sum()}, dataset rows {len(y)}")
reference = results_of(a)
frozen = {k: v for k, v in reference.items() if k.startswith("source/checkpoints") or "projection.sfb" in k}

# 2. SIGKILL during the grid, then the same command again.
b = os.path.join(WORK, "b")
p = subprocess.Popen([SLOWFEAT] + RUN + ["--out", b], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                     start_new_session=True)
deadline = time.time() + 600
while time.time() < deadline and p.poll() is None:
    if len(glob.glob(os.path.join(b, "jobs", "train-*-N4-s1.done"))) >= 2:
        break
    time.sleep(0.05)
check(p.poll() is None, "the run ended before it could be killed")
os.killpg(p.pid, signal.SIGKILL)
p.wait()
time.sleep(0.5)
frozen_b = {k: v for k, v in results_of(b).items() if k.startswith("source/checkpoints") or "projection.sfb" in k}
t0 = time.time()
r = run(RUN + ["--out", b])
print(f"resumed run: {time.time() - t0:.1f} s")
check(r.returncode == 0, "resumed run failed:\n" + r.stdout[-3000:] + r.stderr[-3000:])
check("before)" in r.stdout, "the resumed run did not skip finished jobs: " + r.stdout[-300:])
got = results_of(b)
check(got.keys() == reference.keys(), f"files differ: {sorted(set(got) ^ set(reference))}")
diff = [k for k in reference if reference[k] != got[k]]
check(not diff, f"results differ after SIGKILL + resume: {diff}")
# The frozen parts were not touched by the target runs.
check(frozen_b == {k: got[k] for k in frozen_b}, "source weights or projections changed during the grid")
check(frozen == {k: got[k] for k in frozen}, "source weights or projections differ between runs")

# 3. Refusals.
t0 = time.time()
def refused(args, status, *needles):
    r = run(args)
    text = r.stdout + r.stderr
    check(r.returncode == status and all(n in text for n in needles),
          f"slowfeat {' '.join(args)}: exit {r.returncode}, want {status} and {needles}; got {text.strip()[-400:]}")


refused(["run", "--profile", "fast", "--out", WORK + "/x"], 2, "unknown profile 'fast'")
refused(RUN + ["--set", "grid.modes=none,magic", "--out", WORK + "/x"], 2, "unknown mode 'magic'")
refused(RUN + ["--set", "target.dqn.gamma=2", "--out", WORK + "/x"], 2, "target.dqn.gamma = 2 is outside 0..1")
refused(RUN + ["--set", "grid.configs=20,x", "--out", WORK + "/x"], 2, "grid.configs")
refused(RUN + ["--set", "features.k=600", "--out", WORK + "/x"], 2, "features.k = 600 exceeds")
refused(RUN + ["--set", "target.episodes=5", "--out", a], 1, "another configuration", "target.episodes")
# The grid of a root may change (a campaign adds cells): planned with a second seed, the root
# keeps its finished cells and plans the new ones; planned back, it is the root it was.
PLAN = ["plan", "--profile", "quick", "--config", PROFILE]
r = run(PLAN + ["--seeds", "2", "--out", a])
jobs = open(os.path.join(a, "plan", "jobs.tsv")).read()
check(r.returncode == 0 and '"seeds":1' in r.stdout and '"seeds":2' in r.stdout and "train-none-N4-s2" in jobs
      and json.load(open(os.path.join(a, "run.json")))["config"]["grid"]["seeds"] == 2,
      "a root's grid could not grow: " + r.stdout[-400:] + r.stderr[-400:] + jobs[:300])
r = run(PLAN + ["--out", a])
check(r.returncode == 0 and json.load(open(os.path.join(a, "run.json")))["config"]["grid"]["seeds"] == 1,
      "the root's grid was not planned back: " + r.stderr[-400:])
check(not os.path.exists(WORK + "/x"), "a refused run created its directory")
refused(["train", "--task", "secondary", "--configs", "4", "--transfer", "sfa", "--source", WORK + "/nowhere",
         "--projection", a + "/features/sfa", "--out", WORK + "/y"], 1, "source", "nowhere", "does not exist")
refused(["train", "--task", "secondary", "--configs", "4", "--transfer", "sfa", "--source", a + "/source",
         "--out", WORK + "/y"], 2, "needs transfer.projection")
refused(["train", "--task", "secondary", "--configs", "4", "--transfer", "pca", "--source", a + "/source",
         "--projection", a + "/features/sfa", "--out", WORK + "/y"], 1, "is a sfa projection, transfer.mode is pca")
unevaluated = os.path.join(WORK, "unevaluated")
shutil.copytree(os.path.join(a, "source"), unevaluated, ignore=shutil.ignore_patterns("evaluation*", ".lock"))
refused(["train", "--task", "secondary", "--configs", "4", "--transfer", "full", "--source", unevaluated,
         "--out", WORK + "/y"], 1, "has no evaluation.json: evaluate it first")
refused(["report", WORK + "/nowhere"], 1, "no analysis/analysis.json")
check(not os.path.exists(WORK + "/y"), "a refused train created its --out directory")
print(f"refusals: {time.time() - t0:.1f} s")

# 4. A root kept as results are committed (issue 19, tools/results/keep_results.py): only the
#    small result files (run.json, episodes.csv, train_summary.json, evaluation.json and
#    evaluation/, figures; projections), no checkpoints (but the source's best), resume states,
#    job markers or activation dataset,
#    moved to another path with the original gone. `run` must skip every finished train /
#    evaluate / fit job (only collect, analyze and report run), regenerate the dataset to its
#    recorded CRCs, and `report` must reproduce report.md.
t0 = time.time()
kept = os.path.join(WORK, "kept")
KEEP_TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "results", "keep_results.py")
r = subprocess.run(["/usr/bin/python3", KEEP_TOOL, a, kept], capture_output=True, text=True)
check(r.returncode == 0 and "not finished" not in r.stdout, "keep_results.py failed: " + r.stdout + r.stderr)
check(not glob.glob(os.path.join(kept, "collect", "*.npy")), "the activation dataset was kept")
check(not glob.glob(os.path.join(kept, "targets", "*", "checkpoints", "*")), "checkpoints were kept")
report_a = open(os.path.join(a, "report.md")).read().replace(a, "ROOT")
moved = a + "-moved"
os.rename(a, moved)
try:
    r = run(RUN + ["--out", kept])
    check(r.returncode == 0, "run of the kept root failed:\n" + r.stdout[-3000:] + r.stderr[-3000:])
    # Only collect (its dataset is not kept), analyze and report run again.
    done = re.search(r"all (\d+) jobs done \((\d+) now, (\d+) before\)", r.stdout)
    check(done is not None and done.group(2) == "3" and int(done.group(3)) == int(done.group(1)) - 3,
          "the kept root's finished jobs were not skipped: " + r.stdout[-400:])
    check(open(os.path.join(kept, "report.md")).read().replace(kept, "ROOT") == report_a,
          "report.md of the kept root differs from the original's")
    # A partial grid (a campaign between sessions: here one of two planned seeds per cell) is
    # reported as partial, and the SFA-vs-full verdict names the seeds it lacks.
    partial = os.path.join(WORK, "partial")
    shutil.copytree(kept, partial, ignore=shutil.ignore_patterns(".lock"))
    aj = json.load(open(os.path.join(partial, "analysis", "analysis.json")))
    aj["profile"]["grid"]["seeds"] = 2
    json.dump(aj, open(os.path.join(partial, "analysis", "analysis.json"), "w"))
    r = run(["report", partial])
    text = open(os.path.join(partial, "report.md")).read()
    check(r.returncode == 0 and "finished so far: 1 per cell; the grid is partial" in text and "(1 of 2 seeds; success" in text
          and "1 / 1 seeds: too few for the per-seed test, no ranking" in text,
          "a partial grid's report does not say so: " + r.stderr[-300:] + text[:1500])
    check("1 of 2 seeds" not in report_a and "too few for the per-seed test" in report_a,
          "the finished grid's report calls itself partial")
    got = results_of(kept)
    check(got["collect/hidden.npy"] == reference["collect/hidden.npy"], "the regenerated dataset differs")
    # A changed dataset recipe is caught: a wrong recorded CRC makes collect refuse.
    manifest = os.path.join(kept, "collect", "collect.json")
    record = json.load(open(manifest))
    check(record["float_kernels"] == json.load(open(os.path.join(kept, "run.json")))["float_kernels"]
          and len(record["hidden_moments"]["sum"]) == record["hidden_units"], "collect.json lacks its float kernels or moments")

    def recollect(edit):
        cj = json.loads(json.dumps(record))
        edit(cj)
        json.dump(cj, open(manifest, "w"))
        for f in glob.glob(os.path.join(kept, "collect", "*.npy")):
            os.remove(f)
        return run(["collect", os.path.join(kept, "source"), "--out", os.path.join(kept, "collect"), "--episodes", "4",
                    "--task", "primary"])

    def wrong_crc(cj, f):
        cj["arrays"][f] ^= 1

    r = recollect(lambda cj: wrong_crc(cj, "hidden.npy"))
    check(r.returncode != 0 and "the regenerated hidden.npy has CRC" in r.stderr and "the source model or the code changed" in r.stderr,
          "a dataset CRC mismatch passed: " + r.stderr[-300:])
    check(not os.path.exists(os.path.join(kept, "collect", "hidden.npy")), "a mismatching dataset was left behind")
    # Made with other float kernels (another machine's build): hidden.npy's bits may differ
    # within rounding (the moments agree) and the record stays as it was; a moment beyond
    # rounding, or any other array's CRC, is refused.
    def other_kernels(cj, edit=None):
        cj["float_kernels"] = "other-isa"
        wrong_crc(cj, "hidden.npy")
        if edit:
            edit(cj)

    r = recollect(other_kernels)
    written = open(manifest).read()
    check(r.returncode == 0 and "within their rounding" in r.stdout and json.loads(written)["float_kernels"] == "other-isa"
          and os.path.exists(os.path.join(kept, "collect", "hidden.npy")),
          "a dataset within rounding of another build's was refused or its record rewritten: " + r.stdout[-300:] + r.stderr[-300:])

    def shift_unit(cj):
        cj["hidden_moments"]["sum"][3] += 1.0

    r = recollect(lambda cj: other_kernels(cj, shift_unit))
    check(r.returncode != 0 and "by more than their rounding: unit 3's sum" in r.stderr, "a moment beyond rounding passed: " + r.stderr[-300:])
    r = recollect(lambda cj: other_kernels(cj, lambda c: wrong_crc(c, "action.npy")))
    check(r.returncode != 0 and "action.npy" in r.stderr and "other-isa float kernels" in r.stderr
          and not os.path.exists(os.path.join(kept, "collect", "hidden.npy")), "another build's decisions passed: " + r.stderr[-300:])
    r = recollect(lambda cj: (other_kernels(cj), cj.pop("hidden_moments")))
    check(r.returncode != 0 and "records no hidden_moments" in r.stderr, "a record without moments passed: " + r.stderr[-300:])
    # A report whose figures cannot be drawn says so and exits non-zero.
    r = subprocess.run([SLOWFEAT, "report", kept], capture_output=True, text=True,
                       env=dict(os.environ, SLOWFEAT_PYTHON="/bin/false"))
    check(r.returncode == 1 and "figures were not drawn" in r.stderr, f"report without figures: exit {r.returncode}, {r.stderr[-300:]}")
    check("figures were not drawn" in open(os.path.join(kept, "report.md")).read(), "report.md does not say its figures are missing")
finally:
    os.rename(moved, a)
print(f"kept root: {time.time() - t0:.1f} s")
print("pipeline end to end: ok")
