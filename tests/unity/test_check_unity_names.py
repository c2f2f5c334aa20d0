#!/usr/bin/env python3
"""Cases of check_unity_names.py: small programs of two or three files, written to a scratch folder, with the
clashes it must report and the same names in different scopes, which it must not."""
import importlib.util
import sys
import tempfile
import textwrap
import unittest
from pathlib import Path
from unittest import mock

spec = importlib.util.spec_from_file_location("check_unity_names", Path(__file__).with_name("check_unity_names.py"))
check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check)


def clashing_names(**files):
    """The names check_unity_names reports for a program of the given files (file stem -> source text)."""
    with tempfile.TemporaryDirectory() as folder:
        paths = []
        for stem, text in sorted(files.items()):
            path = Path(folder) / f"{stem}.cpp"
            path.write_text(textwrap.dedent(text))
            paths.append(path)
        return [name for name, _ in check.clashes(paths)]


class Clashes(unittest.TestCase):
    def test_anonymous_namespaces_at_file_scope_are_one_scope(self):
        self.assertEqual(clashing_names(a="namespace { int run(int x) { return x; } }",
                                        b="namespace {\nint run(double x) { return 1; }\n}"), ["run"])

    def test_static_and_anonymous_at_file_scope_clash(self):
        self.assertEqual(clashing_names(a="static int helper() { return 1; }",
                                        b="namespace { int helper(int) { return 2; } }"), ["helper"])

    def test_same_named_namespace_spelled_two_ways_clashes(self):
        self.assertEqual(clashing_names(a="namespace progd::cli { int run() { return 0; } }",
                                        b="namespace progd { namespace cli { int run(int) { return 0; } } }"),
                         ["progd::cli::run"])

    def test_anonymous_inside_a_namespace_clashes_with_the_namespace_itself(self):
        # In one translation unit, unqualified lookup in progd::cli sees both.
        self.assertEqual(clashing_names(a="namespace progd::cli { namespace { int run() { return 0; } } }",
                                        b="namespace progd::cli { int run(int) { return 0; } }"),
                         ["progd::cli::run"])

    def test_inline_namespace_is_its_enclosing_scope(self):
        self.assertEqual(clashing_names(a="namespace lib { inline namespace v1 { int f() { return 0; } } }",
                                        b="namespace lib { int f(int) { return 1; } }"), ["lib::f"])

    def test_qualified_definitions_of_one_class_clash(self):
        self.assertEqual(clashing_names(a="int Totals::add(int x) { return x; }",
                                        b="int Totals :: add(double x) { return 1; }"), ["Totals::add"])

    def test_only_the_clashing_name_of_three_files_is_reported(self):
        self.assertEqual(clashing_names(a="namespace { int shared() { return 0; } int own_a() { return 1; } }",
                                        b="namespace { int own_b() { return 2; } }",
                                        c="static int shared(int) { return 3; }"), ["shared"])


class NoClashes(unittest.TestCase):
    def test_different_named_namespaces(self):
        self.assertEqual(clashing_names(a="namespace progd::cli::cmd_bench { namespace { int run() { return 0; } } }",
                                        b="namespace progd::cli::cmd_eval { namespace { int run() { return 1; } } }"),
                         [])

    def test_a_namespace_and_file_scope(self):
        self.assertEqual(clashing_names(a="namespace tools { int run() { return 0; } }",
                                        b="namespace { int run() { return 1; } }"), [])

    def test_members_of_different_classes(self):
        self.assertEqual(clashing_names(a="void Reader::finish() {}",
                                        b="void Writer<float>::finish() {}"), [])

    def test_class_members_lambdas_and_test_macros(self):
        self.assertEqual(clashing_names(
            a="struct A { int size() const { return 1; } };\nTEST_CASE(\"x\") { auto f = [] { return 1; }; }",
            b="struct B { int size() const { return 2; } };\nTEST_CASE(\"y\") { auto f = [] { return 2; }; }"), [])


class CommandLine(unittest.TestCase):
    def test_a_program_folder_with_a_clash_fails(self):
        with tempfile.TemporaryDirectory() as folder:
            tests_dir, program = Path(folder) / "tests", Path(folder) / "cli"
            (tests_dir / "module").mkdir(parents=True)
            program.mkdir()
            (tests_dir / "module" / "a.cpp").write_text("namespace { int f() { return 0; } }\n")
            (program / "cmd_a.cpp").write_text("namespace { int run() { return 0; } }\n")
            (program / "cmd_b.cpp").write_text("namespace { int run(int) { return 0; } }\n")
            with mock.patch.object(sys, "argv", ["check_unity_names.py", str(tests_dir)]):
                self.assertEqual(check.main(), 0)
            with mock.patch.object(sys, "argv", ["check_unity_names.py", "--program", str(program), str(tests_dir)]):
                self.assertEqual(check.main(), 1)


if __name__ == "__main__":
    unittest.main()
