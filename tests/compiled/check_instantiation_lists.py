#!/usr/bin/env python3
"""The explicit instantiation lists stay complete: in the modules dyngraph::compiled covers, every public
`template <class Scalar>` function or class of a header is named in that header's DYNGRAPH_INSTANTIATIONS_* list,
the list is declared extern (DYNGRAPH_EXTERN_FLOAT_DOUBLE) and defined in include/dyngraph/compiled/<module>.cpp.
Likewise for the ProgD headers and dyngraph::progd_compiled: every public Scalar template of
progd_reference/include/progd/ is named in its header's PROGD_INSTANTIATIONS_* list, declared extern
(PROGD_EXTERN_FLOAT) and defined (PROGD_DEFINE_FLOAT) in one of progd_reference/compiled/*.cpp. (Whether each
entry matches its template is checked by the compiler when it builds the libraries.)

usage: check_instantiation_lists.py SOURCE_DIR"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1])


def scalar_templates(lines):
    """Names of the public classes and functions declared as `template <class Scalar>` (or `= float`)."""
    names, in_detail = set(), 0
    for i, line in enumerate(lines):
        if re.match(r"^namespace (?:[\w:]+::)?detail \{", line):  # `detail` or `dyngraph::ad::detail`
            in_detail += 1
        elif re.match(r"^\}\s*// namespace (?:[\w:]+::)?detail\b", line):
            in_detail -= 1
        elif re.fullmatch(r"template <class Scalar(?: = float)?>", line) and not in_detail and i + 1 < len(lines):
            following = lines[i + 1]
            if following.startswith("using") or following.rstrip().endswith(";"):
                continue  # aliases and forward declarations
            if re.search(r"\b\w+<Scalar>::~?\w+\(", following):
                continue  # a member of a class template defined outside its class (the class is listed)
            m = re.match(r"^(?:class|struct) (\w+)", following) or re.match(r"^.*?\b(operator\S+?|\w+)\(", following)
            if m:
                names.add(m.group(1))
    return names


def check(headers, prefix, extern, define, sources_of, where_defined):
    """Problems of `headers`, whose lists are `<prefix>_*`, declared with `extern(list)` and defined with
    `define(list)` in one of sources_of(header) (described as where_defined(header))."""
    problems = []
    for header in headers:
        text = header.read_text()
        names = scalar_templates(text.splitlines())
        where = header.relative_to(root)
        lists = re.findall(rf"^#define ({prefix}_\w+)\(PREFIX, Scalar\)((?:.*\\\n)*.*)", text, re.M)
        if not names:
            if lists:
                problems.append(f"{where}: has an instantiation list but no Scalar template")
            continue
        if len(lists) != 1:
            problems.append(f"{where}: expected one {prefix}_* list, found {len(lists)}")
            continue
        macro, body = lists[0]
        listed = set(re.findall(r"\b(operator\S+?|\w+)<Scalar>[;(]", body))
        for name in sorted(names - listed):
            problems.append(f"{where}: template {name} is missing from {macro}")
        if f"{extern}({macro})" not in text:
            problems.append(f"{where}: {macro} is never declared extern ({extern})")
        if not any(s.exists() and f"{define}({macro})" in s.read_text() for s in sources_of(header)):
            problems.append(f"{where}: {macro} is not defined in {where_defined(header)}")
    return problems


covered = ["autodiff", "nn", "optim", "parallel", "io/checkpoint.hpp", "mp/aggregation.hpp", "mp/pooling.hpp",
           "mp/node_features.hpp", "mp/hetero_conv.hpp",
           "core/batch.hpp", "core/node_store.hpp", "core/relation_store.hpp", "train/fit.hpp"]
headers = []
for entry in covered:
    path = root / "include/dyngraph" / entry
    headers += sorted(path.glob("*.hpp")) if path.is_dir() else [path]
problems = check(headers, "DYNGRAPH_INSTANTIATIONS", "DYNGRAPH_EXTERN_FLOAT_DOUBLE", "DYNGRAPH_DEFINE_FLOAT_DOUBLE",
                 lambda h: [root / "include/dyngraph/compiled" / f"{h.parent.name}.cpp"],
                 lambda h: f"include/dyngraph/compiled/{h.parent.name}.cpp")

progd_headers = sorted((root / "progd_reference/include/progd").glob("*.hpp"))
progd_sources = sorted((root / "progd_reference/compiled").glob("*.cpp"))
problems += check(progd_headers, "PROGD_INSTANTIATIONS", "PROGD_EXTERN_FLOAT", "PROGD_DEFINE_FLOAT",
                  lambda h: progd_sources, lambda h: "progd_reference/compiled/*.cpp")

for p in problems:
    print(p)
print(f"{len(headers) + len(progd_headers)} headers checked, {len(problems)} problems")
sys.exit(1 if problems else 0)
