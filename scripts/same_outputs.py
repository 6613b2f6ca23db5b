#!/usr/bin/env python3
"""Runs every ready-made case with two dusty binaries and compares their outputs byte for
byte: the check that a change of structure changed no result.

    scripts/same_outputs.py BEFORE AFTER [--steps N] [--threads T] [--only NAME ...]

BEFORE and AFTER are dusty executables (copy the binary of the commit before the change
somewhere first, e.g. `cp target/release/dusty /tmp/dusty_before`). Each case of cases/ and
cases/stress/ (sweeps aside) runs shortened to N steps (default 300; 0: as it is), its sampling windows
moved to start after a tenth of the run, once with each binary and T threads (default 2),
into a scratch folder. Every output file must be equal byte for byte, but for the fields of
summary.json that measure the machine (wall time). Exit status 1 when any differs, with the
files named.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# fields of summary.json that depend on the machine, not on the results
MACHINE = {"wall_time_s"}


def shortened(text, steps):
    """The case with at most `steps` steps and its windows starting after a tenth of them."""
    if steps == 0:
        return text
    m = re.search(r"^steps = (\d+)", text, re.M)
    if m is None:
        return text
    n = min(int(m.group(1)), steps)
    text = text[: m.start()] + f"steps = {n}" + text[m.end() :]
    dt = re.search(r'^dt = "([0-9.e+-]+) us"', text, re.M)
    if dt:
        start = float(dt.group(1)) * n / 10
        text = re.sub(r'^start = "[^"]*"', f'start = "{start:g} us"', text, flags=re.M)
    return text


def ready_made(only=None):
    """The ready-made cases, relative to cases/ (sweeps aside; with `only`, those whose name
    holds one of its strings)."""
    cases = sorted(
        f
        for f in os.listdir(os.path.join(ROOT, "cases"))
        if f.endswith(".toml") and not f.startswith("sweep")
    ) + sorted(
        "stress/" + f
        for f in os.listdir(os.path.join(ROOT, "cases", "stress"))
        if f.endswith(".toml")
    )
    if only:
        cases = [c for c in cases if any(o in c for o in only)]
    return cases


def run(binary, case, out, threads):
    p = subprocess.run(
        [binary, "run", case, "--out", out, "--threads", str(threads), "--force"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    return p.returncode, p.stderr


def files(d):
    return sorted(
        os.path.relpath(os.path.join(a, f), d) for a, _, fs in os.walk(d) for f in fs
    )


def same(a, b, name):
    with open(a, "rb") as fa, open(b, "rb") as fb:
        x, y = fa.read(), fb.read()
    if name == "summary.json":
        x, y = json.loads(x), json.loads(y)
        for k in MACHINE:
            x.pop(k, None)
            y.pop(k, None)
    return x == y


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None)
    a = ap.parse_args()
    cases = ready_made(a.only)
    scratch = tempfile.mkdtemp(prefix="dusty-same-")
    bad = []
    for c in cases:
        text = open(os.path.join(ROOT, "cases", c)).read()
        # the shortened case beside the originals (paths in it are relative to cases/)
        folder, name = os.path.split(c)
        tmp = os.path.join(ROOT, "cases", folder, f".same_{name}")
        with open(tmp, "w") as f:
            f.write(shortened(text, a.steps))
        outs = []
        try:
            # both into the same folder (its path is in case.toml), the first moved aside
            out = os.path.join(scratch, c[:-5].replace("/", "_"))
            for k, binary in enumerate([a.before, a.after]):
                rc, err = run(os.path.abspath(binary), tmp, out, a.threads)
                kept = f"{out}.{k}"
                if os.path.isdir(out):
                    os.rename(out, kept)
                else:
                    os.makedirs(kept)
                outs.append((rc, err.strip().splitlines()[-1:] if rc else [], kept))
        finally:
            os.remove(tmp)
        (ra, ea, da), (rb, eb, db) = outs
        if ra != rb:
            bad.append(f"{c}: exit {ra} before, {rb} after {ea} {eb}")
            print(f"DIFFERS {c}: exit status {ra} / {rb}", flush=True)
            continue
        fa, fb = files(da), files(db)
        diff = sorted(set(fa) ^ set(fb))
        diff += [f for f in fa if f in fb and not same(os.path.join(da, f), os.path.join(db, f), f)]
        if diff:
            bad.append(f"{c}: {', '.join(diff)}")
        print(f"{'DIFFERS' if diff else 'same   '} {c}: {len(fa)} files{' (exit ' + str(ra) + ')' if ra else ''}"
              + (f"; differ: {', '.join(diff)}" if diff else ""), flush=True)
    shutil.rmtree(scratch)
    print(f"{len(cases) - len(bad)} of {len(cases)} cases gave the same outputs")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
