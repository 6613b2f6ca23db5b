#!/usr/bin/env python3
"""Runs ready-made cases with two dusty binaries over several seeds and compares the
statistics of their summaries: the check for a change that reorders random draws (the
results then differ bit for bit but must not differ beyond noise).

    scripts/same_statistics.py BEFORE AFTER [--seeds K] [--first-seed S] [--steps N]
                               [--threads T] [--only NAME ...] [--limit Z]

Each case of cases/ and cases/stress/ (sweeps aside; `--only` keeps those whose name holds
one of the given strings) runs shortened as in scripts/same_outputs.py (N steps, default
300) with seeds S..S+K-1 (default 1..6) and each binary. For every count and energy of
summary.json (pair and wall collisions, near-surface and away collisions, surface impacts,
dissipated energies, final kinetic energy), the differences d_s = after - before of the
runs of one seed s (paired: both start from the same fill and inflow) give
t = mean(d) / (sd(d) / sqrt(K)). A quantity equal in every run is `same`. Exit status 1
when some |t| exceeds Z (default 5: with 6 seeds, t has 5 degrees of freedom and
|t| > 5 a chance of 0.4 % a quantity where nothing changed).
"""
import argparse
import json
import math
import os
import re
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from same_outputs import ROOT, ready_made, run, shortened  # noqa: E402

FIELDS = [
    "pair_collisions",
    "wall_collisions",
    "collisions_near_surface",
    "collisions_away",
    "surface_impacts",
    "dissipated_pairs",
    "dissipated_walls",
    "kinetic_energy_final",
]


def with_seed(text, seed):
    if re.search(r"^seed = \d+", text, re.M):
        return re.sub(r"^seed = \d+", f"seed = {seed}", text, count=1, flags=re.M)
    return text.replace("[run]\n", f"[run]\nseed = {seed}\n", 1)


def stats(xs):
    m = sum(xs) / len(xs)
    v = sum((x - m) ** 2 for x in xs) / max(len(xs) - 1, 1)
    return m, v


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--limit", type=float, default=5.0)
    a = ap.parse_args()
    cases = ready_made(a.only)
    scratch = tempfile.mkdtemp(prefix="dusty-stats-")
    worst, bad = 0.0, []
    for c in cases:
        text = open(os.path.join(ROOT, "cases", c)).read()
        folder, name = os.path.split(c)
        tmp = os.path.join(ROOT, "cases", folder, f".stats_{name}")
        runs = {0: [], 1: []}
        try:
            for seed in range(a.first_seed, a.first_seed + a.seeds):
                with open(tmp, "w") as f:
                    f.write(with_seed(shortened(text, a.steps), seed))
                for k, binary in enumerate([a.before, a.after]):
                    out = os.path.join(scratch, f"{c[:-5].replace('/', '_')}_{seed}_{k}")
                    rc, err = run(os.path.abspath(binary), tmp, out, a.threads)
                    s = os.path.join(out, "summary.json")
                    if rc or not os.path.exists(s):
                        runs[k].append(None)
                    else:
                        runs[k].append(json.load(open(s)))
                    shutil.rmtree(out, ignore_errors=True)
        finally:
            os.remove(tmp)
        if any(r is None for r in runs[0] + runs[1]):
            ok = [sum(r is not None for r in runs[k]) for k in (0, 1)]
            if ok[0] != ok[1]:
                bad.append(c)
            print(f"{c}: runs that finished, before {ok[0]}, after {ok[1]} of {a.seeds}")
            continue
        parts = []
        for f in FIELDS:
            if f not in runs[0][0]:
                continue
            xb = [float(r[f]) for r in runs[0]]
            xa = [float(r[f]) for r in runs[1]]
            mb, ma = stats(xb)[0], stats(xa)[0]
            if xb == xa:
                parts.append(f"{f} same")
                continue
            md, vd = stats([x - y for x, y in zip(xa, xb)])
            se = math.sqrt(vd / len(xb))
            z = md / se if se > 0 else math.inf
            worst = max(worst, abs(z))
            rel = (ma - mb) / abs(mb) if mb else math.inf
            parts.append(f"{f} {rel:+.2%} (t {z:+.1f})")
            if abs(z) > a.limit:
                bad.append(f"{c}: {f}")
        print(f"{c}: " + "; ".join(parts), flush=True)
    shutil.rmtree(scratch)
    print(f"largest |t| {worst:.2f}; {len(bad)} beyond {a.limit}: {', '.join(bad)}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
