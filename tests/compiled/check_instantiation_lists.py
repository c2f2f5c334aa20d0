#!/usr/bin/env python3
"""The explicit instantiation lists stay complete: in the modules dyngraph::compiled covers, every public
`template <class Scalar>` function or class of a header is named in that header's DYNGRAPH_INSTANTIATIONS_* list,
the list is declared extern (DYNGRAPH_EXTERN_FLOAT_DOUBLE) and defined in include/dyngraph/compiled/<module>.cpp. (Whether each
entry matches its template is checked by the compiler when it builds dyngraph_compiled.)

usage: check_instantiation_lists.py SOURCE_DIR"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1])
covered = ["autodiff", "nn", "optim", "parallel", "io/checkpoint.hpp", "mp/aggregation.hpp", "mp/pooling.hpp",
           "mp/node_features.hpp"]
headers = []
for entry in covered:
    path = root / "include/dyngraph" / entry
    headers += sorted(path.glob("*.hpp")) if path.is_dir() else [path]

problems = []
for header in headers:
    text = header.read_text()
    lines = text.splitlines()
    names, in_detail = set(), 0
    for i, line in enumerate(lines):
        if re.match(r"^namespace detail \{", line):
            in_detail += 1
        elif re.match(r"^\}\s*// namespace detail", line):
            in_detail -= 1
        elif line == "template <class Scalar>" and not in_detail and i + 1 < len(lines):
            following = lines[i + 1]
            if following.startswith("using") or following.rstrip().endswith(";"):
                continue  # aliases and forward declarations
            m = re.match(r"^(?:class|struct) (\w+)", following) or re.match(r"^.*?\b(operator\S+?|\w+)\(", following)
            if m:
                names.add(m.group(1))
    where = header.relative_to(root)
    lists = re.findall(r"^#define (DYNGRAPH_INSTANTIATIONS_\w+)\(PREFIX, Scalar\)((?:.*\\\n)*.*)", text, re.M)
    if not names:
        if lists:
            problems.append(f"{where}: has an instantiation list but no Scalar template")
        continue
    if len(lists) != 1:
        problems.append(f"{where}: expected one DYNGRAPH_INSTANTIATIONS_* list, found {len(lists)}")
        continue
    macro, body = lists[0]
    listed = set(re.findall(r"\b(operator\S+?|\w+)<Scalar>[;(]", body))
    for name in sorted(names - listed):
        problems.append(f"{where}: template {name} is missing from {macro}")
    if f"DYNGRAPH_EXTERN_FLOAT_DOUBLE({macro})" not in text:
        problems.append(f"{where}: {macro} is never declared extern (DYNGRAPH_EXTERN_FLOAT_DOUBLE)")
    module = header.parent.name
    source = root / "include/dyngraph/compiled" / f"{module}.cpp"
    if not source.exists() or f"DYNGRAPH_DEFINE_FLOAT_DOUBLE({macro})" not in source.read_text():
        problems.append(f"{where}: {macro} is not defined in include/dyngraph/compiled/{module}.cpp")

for p in problems:
    print(p)
print(f"{len(headers)} headers checked, {len(problems)} problems")
sys.exit(1 if problems else 0)
