#!/usr/bin/env python3
"""Fails when two source files of one unity-built test program define a function of the same name at namespace scope.

With DYNGRAPH_UNITY_BUILD (cmake/dyngraphUnityBuild.cmake) the files of a test program share one translation
unit. Two file-local helpers of the same name then meet: the same signature fails to compile, but different
signatures silently form one overload set, and a call in one file may pick the other file's helper. So every
function defined at namespace scope (in an anonymous or named namespace, or at file scope) must have a name no
other file of its program defines.

usage: check_unity_names.py TESTS_DIR [MODULE...]: checks the .cpp files of each folder TESTS_DIR/MODULE (the
sources of test_MODULE), and of TESTS_DIR/*/cli (the command-line test programs), default all folders.
"""
import re
import sys
from pathlib import Path

IDENT = re.compile(r"[A-Za-z_]\w*")
MACRO = re.compile(r"[A-Z][A-Z0-9]*_[A-Z0-9_]*")


def strip_comments_and_literals(text):
    """The text with comments, string and character literals and preprocessor lines blanked out."""
    pattern = re.compile(
        r'//[^\n]*|/\*.*?\*/|R"(?P<delim>[^(\s]*)\(.*?\)(?P=delim)"|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\''
        r"|^[ \t]*#[^\n]*(?:\\\n[^\n]*)*",
        re.S | re.M)
    return pattern.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def function_name(head):
    """The name of the function a namespace-scope statement head ('... name(params) const') defines, or None."""
    depth = 0
    for i, ch in enumerate(head):
        if ch == "<":
            depth += 1
        elif ch == ">":
            depth -= 1
        elif ch == "(" and depth <= 0:
            names = IDENT.findall(head[:i])
            if not names or "operator" in head[:i]:
                return None
            name = names[-1]
            # Macros at namespace scope (TEST_CASE, TEST_CASE_TEMPLATE, ...) are not the program's helpers.
            if MACRO.fullmatch(name) or "=" in head[:i]:
                return None
            return name
    return None


def namespace_scope_functions(text):
    """Names of the functions defined at namespace scope in the (comment-free) source text."""
    names = set()
    stack = []  # one entry per open brace: True if it opened a namespace
    head_start = 0
    for i, ch in enumerate(text):
        if ch == "{":
            head = text[head_start:i]
            at_namespace_scope = all(stack)
            is_namespace = at_namespace_scope and re.search(r"\bnamespace\b[\w:\s]*$", head) is not None
            is_linkage = at_namespace_scope and re.search(r'\bextern\s*$', head) is not None
            if at_namespace_scope and not is_namespace and not is_linkage:
                if not re.search(r"\b(struct|class|union|enum)\b", head):
                    name = function_name(" ".join(head.split()))
                    if name:
                        names.add(name)
            stack.append(is_namespace or is_linkage)
            head_start = i + 1
        elif ch == "}":
            if stack:
                stack.pop()
            head_start = i + 1
        elif ch == ";":
            head_start = i + 1
    return names


def clashes(files):
    """(name, [files]) for every function name defined at namespace scope in more than one of the files."""
    where = {}
    for path in files:
        for name in namespace_scope_functions(strip_comments_and_literals(path.read_text())):
            where.setdefault(name, []).append(path)
    return sorted((name, paths) for name, paths in where.items() if len(paths) > 1)


def main():
    tests_dir = Path(sys.argv[1])
    modules = sys.argv[2:] or sorted(p.name for p in tests_dir.iterdir() if p.is_dir())
    programs = [tests_dir / m for m in modules] + sorted(tests_dir.glob("*/cli"))
    failures = 0
    for folder in programs:
        files = sorted(folder.glob("*.cpp"))
        for name, paths in clashes(files):
            failures += 1
            print(f"{folder.relative_to(tests_dir)}: '{name}' is defined at namespace scope in "
                  + ", ".join(p.name for p in paths)
                  + "; give each file's helper its own name or move one shared helper into the test support files")
    if failures:
        return 1
    print(f"{len(programs)} test programs: no function name defined at namespace scope in two files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
