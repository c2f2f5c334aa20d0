#!/usr/bin/env python3
"""The separately compiled functions stay consistent (see include/dyngraph/util/compiled_functions.hpp and
progd_reference/include/progd/compiled_functions.hpp): every DYNGRAPH_DECL (PROGD_DECL) function of a header has
its body guarded by `#if DYNGRAPH_FUNCTION_BODIES` (`#if PROGD_FUNCTION_BODIES`), so that with DYNGRAPH_COMPILED
(PROGD_COMPILED) a translation unit sees only the declaration; every header with such functions is included by the
library source that compiles the bodies (include/dyngraph/compiled/forecast.cpp,
progd_reference/compiled/functions.cpp), and no other library source compiles them (each body in exactly one
object).

usage: check_compiled_functions.py SOURCE_DIR"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1])
problems = []


def check(prefix, include, headers_dir, compiled, bodies_source):
    """Checks the PREFIX_DECL functions of the headers under include/headers_dir; returns how many there are."""
    included = set(re.findall(r'^#include "([^"]+)"', bodies_source.read_text(), re.M))
    guard = f"#if {prefix}_FUNCTION_BODIES"
    bodies_name = bodies_source.relative_to(root)
    headers = [h for h in sorted((include / headers_dir).rglob("*.hpp")) if h.name != "compiled_functions.hpp"]
    declared = 0
    for header in headers:
        lines = header.read_text().splitlines()
        decls = [i for i, line in enumerate(lines) if line.startswith(f"{prefix}_DECL ")]
        if not decls:
            continue
        declared += len(decls)
        name = str(header.relative_to(include))
        if name not in included:
            problems.append(f"{name}: declares {prefix}_DECL functions but {bodies_name} does not include it")
        for i in decls:
            guarded_before = i > 0 and lines[i - 1] == guard  # out-of-class member definition
            # a free function: the signature, then the guard / body / `#else` / `;` / `#endif`
            j = i
            while j < len(lines) and not lines[j].startswith("#"):
                j += 1
            guarded_after = j < len(lines) and lines[j] == guard
            if guarded_after:
                k = j + 1
                while k < len(lines) and not lines[k].startswith("#"):
                    k += 1
                guarded_after = lines[k:k + 3] == ["#else", ";", "#endif"]
            if not (guarded_before or guarded_after):
                problems.append(f"{name}:{i + 1}: {prefix}_DECL function whose body is not guarded by "
                                f"{guard} ... #else ; #endif")
    for source in sorted(compiled.glob("*.cpp")):
        if source != bodies_source and f"{prefix}_COMPILED_FUNCTION_BODIES" in source.read_text():
            problems.append(f"{source.relative_to(root)}: only {bodies_name} may compile the function bodies")
    print(f"{declared} {prefix}_DECL functions checked")
    return declared


check("DYNGRAPH", root / "include", "dyngraph", root / "include/dyngraph/compiled",
      root / "include/dyngraph/compiled/forecast.cpp")
check("PROGD", root / "progd_reference/include", "progd", root / "progd_reference/compiled",
      root / "progd_reference/compiled/functions.cpp")
for p in problems:
    print(p)
print(f"{len(problems)} problems")
sys.exit(1 if problems else 0)
