#!/usr/bin/env python3
"""Fails when two source files of one unity-built program define a function of the same name in the same scope.

With DYNGRAPH_UNITY_BUILD (cmake/dyngraphUnityBuild.cmake) the files of a program share one translation unit. Two
file-local helpers of the same name in one namespace then meet: the same signature fails to compile, but different
signatures silently form one overload set, and a call in one file may pick the other file's helper. So a function
defined at namespace scope must have a name no other file of its program defines in the same namespace.

Scopes: the named namespaces around a definition (`namespace a::b {` and `namespace a { namespace b {` are the
same), and the class or namespace that qualifies its name (`void Totals::add()`). Anonymous namespaces are not a
scope of their own: in one translation unit every file's anonymous namespace inside `a` is the same namespace, and
unqualified lookup in `a` sees its members, so a helper in an anonymous namespace, one `static` at file scope and
one in `a` itself all clash when they share a name and enclosing named namespaces. Inline namespaces and
`extern "C"` blocks count as their enclosing scope too.

usage: check_unity_names.py [--program DIR]... TESTS_DIR [MODULE...]: checks the .cpp files of each folder
TESTS_DIR/MODULE (the sources of test_MODULE, default all folders), of TESTS_DIR/*/cli (the command-line test
programs) and of each --program DIR (for example the progd command's cli/).
"""
import argparse
import re
import sys
from pathlib import Path

IDENT = re.compile(r"[A-Za-z_]\w*")
MACRO = re.compile(r"[A-Z][A-Z0-9]*_[A-Z0-9_]*")
# A namespace-scope brace opens a namespace: `namespace {`, `namespace a::b {`, `inline namespace v1 {`.
NAMESPACE_HEAD = re.compile(r"\b(?P<inline>inline\s+)?namespace\b(?P<name>[\w:\s]*)$")
# The qualification of a defined name, `Outer<T>::Inner::` in `void Outer<T>::Inner::f(`.
QUALIFIER = re.compile(r"((?:[A-Za-z_]\w*\s*(?:<[^<>()]*>)?\s*::\s*)*)([A-Za-z_]\w*)\s*$")


def strip_comments_and_literals(text):
    """The text with comments, string and character literals and preprocessor lines blanked out."""
    pattern = re.compile(
        r'//[^\n]*|/\*.*?\*/|R"(?P<delim>[^(\s]*)\(.*?\)(?P=delim)"|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\''
        r"|^[ \t]*#[^\n]*(?:\\\n[^\n]*)*",
        re.S | re.M)
    return pattern.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def defined_function(head):
    """(qualifier, name) of the function a namespace-scope statement head ('... A::name(params) const') defines,
    qualifier a tuple of the class or namespace names before the name (empty if unqualified), or None."""
    depth = 0
    for i, ch in enumerate(head):
        if ch == "<":
            depth += 1
        elif ch == ">":
            depth -= 1
        elif ch == "(" and depth <= 0:
            before = head[:i]
            match = QUALIFIER.search(before)
            if not match or "operator" in before:
                return None
            name = match.group(2)
            # Macros at namespace scope (TEST_CASE, TEST_CASE_TEMPLATE, ...) are not the program's helpers.
            if MACRO.fullmatch(name) or "=" in before:
                return None
            qualifier = re.sub(r"<[^<>()]*>", "", match.group(1))
            return tuple(IDENT.findall(qualifier)), name
    return None


def namespace_scope_functions(text):
    """(scope, name) of every function defined at namespace scope in the (comment-free) source text; scope is the
    tuple of enclosing named namespaces followed by the name's qualifier."""
    found = set()
    stack = []  # one entry per open brace: the named namespaces it opens ((), for an anonymous one), or None
    head_start = 0
    for i, ch in enumerate(text):
        if ch == "{":
            head = text[head_start:i]
            at_namespace_scope = all(entry is not None for entry in stack)
            opened = None
            if at_namespace_scope:
                namespace = NAMESPACE_HEAD.search(head)
                if namespace:
                    # An inline namespace's members are members of the enclosing one for lookup.
                    opened = () if namespace.group("inline") else tuple(IDENT.findall(namespace.group("name")))
                elif re.search(r"\bextern\s*$", head):
                    opened = ()
                elif not re.search(r"\b(struct|class|union|enum)\b", head):
                    function = defined_function(" ".join(head.split()))
                    if function:
                        qualifier, name = function
                        enclosing = tuple(part for entry in stack for part in entry)
                        found.add((enclosing + qualifier, name))
            stack.append(opened)
            head_start = i + 1
        elif ch == "}":
            if stack:
                stack.pop()
            head_start = i + 1
        elif ch == ";":
            head_start = i + 1
    return found


def clashes(files):
    """(qualified name, [files]) for every function defined in the same scope in more than one of the files."""
    where = {}
    for path in files:
        for scope, name in namespace_scope_functions(strip_comments_and_literals(path.read_text())):
            where.setdefault("::".join(scope + (name,)), []).append(path)
    return sorted((name, paths) for name, paths in where.items() if len(paths) > 1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--program", action="append", default=[], type=Path,
                        help="a folder whose .cpp files make one unity-built program")
    parser.add_argument("tests_dir", type=Path)
    parser.add_argument("modules", nargs="*")
    options = parser.parse_args()
    tests_dir = options.tests_dir
    modules = options.modules or sorted(p.name for p in tests_dir.iterdir() if p.is_dir())
    programs = [(tests_dir / m, m) for m in modules]
    programs += [(folder, str(folder.relative_to(tests_dir))) for folder in sorted(tests_dir.glob("*/cli"))]
    programs += [(folder, str(folder)) for folder in options.program]
    failures = 0
    for folder, shown in programs:
        files = sorted(folder.glob("*.cpp"))
        for name, paths in clashes(files):
            failures += 1
            print(f"{shown}: '{name}' is defined in " + ", ".join(p.name for p in paths)
                  + "; give each file's helper its own name or namespace, or move one shared helper into a "
                  "support file")
    if failures:
        return 1
    print(f"{len(programs)} programs: no function defined in the same scope in two files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
