#!/usr/bin/env python3
"""The separately compiled functions stay consistent (see include/dyngraph/util/compiled_functions.hpp): every
DYNGRAPH_DECL function of a header has its body guarded by `#if DYNGRAPH_FUNCTION_BODIES` (so that with
DYNGRAPH_COMPILED a translation unit sees only the declaration), every header with such functions is included by
include/dyngraph/compiled/forecast.cpp (which compiles the bodies), and no other library source compiles them
(each body in exactly one object).

usage: check_compiled_functions.py SOURCE_DIR"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1])
include = root / "include"
compiled = include / "dyngraph/compiled"
bodies_source = compiled / "forecast.cpp"
included = set(re.findall(r'^#include "([^"]+)"', bodies_source.read_text(), re.M))
problems = []
headers = [h for h in sorted((include / "dyngraph").rglob("*.hpp")) if h.name != "compiled_functions.hpp"]
declared = 0
for header in headers:
    lines = header.read_text().splitlines()
    decls = [i for i, line in enumerate(lines) if line.startswith("DYNGRAPH_DECL ")]
    if not decls:
        continue
    declared += len(decls)
    name = str(header.relative_to(include))
    if name not in included:
        problems.append(f"{name}: declares DYNGRAPH_DECL functions but compiled/forecast.cpp does not include it")
    for i in decls:
        guarded_before = i > 0 and lines[i - 1] == "#if DYNGRAPH_FUNCTION_BODIES"  # out-of-class member definition
        # a free function: the signature, then `#if DYNGRAPH_FUNCTION_BODIES` / body / `#else` / `;` / `#endif`
        j = i
        while j < len(lines) and not lines[j].startswith("#"):
            j += 1
        guarded_after = j < len(lines) and lines[j] == "#if DYNGRAPH_FUNCTION_BODIES"
        if guarded_after:
            k = j + 1
            while k < len(lines) and not lines[k].startswith("#"):
                k += 1
            guarded_after = lines[k:k + 3] == ["#else", ";", "#endif"]
        if not (guarded_before or guarded_after):
            problems.append(f"{name}:{i + 1}: DYNGRAPH_DECL function whose body is not guarded by "
                            "#if DYNGRAPH_FUNCTION_BODIES ... #else ; #endif")
for source in sorted(compiled.glob("*.cpp")):
    if source != bodies_source and "DYNGRAPH_COMPILED_FUNCTION_BODIES" in source.read_text():
        problems.append(f"{source.relative_to(root)}: only compiled/forecast.cpp may compile the function bodies")

for p in problems:
    print(p)
print(f"{declared} DYNGRAPH_DECL functions checked, {len(problems)} problems")
sys.exit(1 if problems else 0)
