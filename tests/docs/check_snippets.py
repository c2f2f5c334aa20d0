#!/usr/bin/env python3
"""Docs never go stale: every code block in docs/*.md and README.md that is announced by a marker line

    <!-- snippet: examples/graph_tour.cpp#schema -->

must equal, line for line, the region between the two `// [schema]` lines of that source file. Also checks that
every file a marker names exists. Exits non-zero listing each mismatch."""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1])
marker = re.compile(r"<!--\s*snippet:\s*(\S+)#(\S+)\s*-->")
problems = []
checked = 0


def region(path, name):
    lines = (root / path).read_text().splitlines()
    tag = f"// [{name}]"
    idx = [i for i, line in enumerate(lines) if line.strip() == tag]
    if len(idx) != 2:
        return None
    return lines[idx[0] + 1 : idx[1]]


for doc in sorted(list((root / "docs").glob("*.md")) + [root / "README.md"]):
    if not doc.exists():
        continue
    lines = doc.read_text().splitlines()
    for i, line in enumerate(lines):
        m = marker.search(line)
        if not m:
            continue
        src, name = m.group(1), m.group(2)
        where = f"{doc.relative_to(root)}:{i + 1}"
        if not (root / src).exists():
            problems.append(f"{where}: names {src}, which does not exist")
            continue
        expected = region(src, name)
        if expected is None:
            problems.append(f"{where}: {src} has no region // [{name}] ... // [{name}]")
            continue
        if i + 1 >= len(lines) or not lines[i + 1].startswith("```"):
            problems.append(f"{where}: the marker must be followed by a code block")
            continue
        end = i + 2
        while end < len(lines) and not lines[end].startswith("```"):
            end += 1
        block = lines[i + 2 : end]
        checked += 1
        if block != expected:
            problems.append(f"{where}: code block differs from {src}#{name}")

if problems:
    print("\n".join(problems))
    sys.exit(1)
print(f"{checked} snippets match their sources")
