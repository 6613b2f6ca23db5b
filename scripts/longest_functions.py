#!/usr/bin/env python3
"""The longest functions of the crates' sources (core, plugins, src), in lines from the
`fn` line to its closing brace: `scripts/longest_functions.py [N] [GIT_REV]` (default the
20 longest of the working tree; with GIT_REV, of that commit)."""
import re
import subprocess
import sys

N = int(sys.argv[1]) if len(sys.argv) > 1 else 20
REV = sys.argv[2] if len(sys.argv) > 2 else None
FN = re.compile(r"^(\s*)(pub(\([a-z]+\))? )?(const )?(unsafe )?fn (\w+)")


def sources():
    if REV:
        names = subprocess.run(["git", "ls-tree", "-r", "--name-only", REV], capture_output=True,
                               text=True, check=True).stdout.split()
    else:
        names = subprocess.run(["git", "ls-files"], capture_output=True, text=True,
                               check=True).stdout.split()
    for n in names:
        if n.endswith(".rs") and n.split("/")[0] in ("core", "plugins", "src"):
            text = (subprocess.run(["git", "show", f"{REV}:{n}"], capture_output=True, text=True,
                                   check=True).stdout if REV else open(n).read())
            yield n, text.split("\n")


found = []
for name, lines in sources():
    for i, line in enumerate(lines):
        m = FN.match(line)
        if not m or line.rstrip().endswith(";"):
            continue
        indent = m.group(1)
        for j in range(i + 1, len(lines)):
            if lines[j] == indent + "}":
                found.append((j - i + 1, f"{name}:{i + 1}", m.group(6)))
                break
found.sort(reverse=True)
for n, where, fn in found[:N]:
    print(f"{n:5} {fn:32} {where}")
