"""Architecture checks on the sources: no import cycle between the files of any crate of the
workspace (issue 17), and the checker itself finds the cycles it must find."""

import pathlib
import textwrap

import pytest

from module_graph import Crate, cycles, workspace_crates

CHECKED = workspace_crates(pathlib.Path(__file__).resolve().parents[2])


def test_every_crate_of_the_workspace_is_checked():
    assert {"controllers", "harness", "mpc", "fmi-import", "xtask"} <= set(CHECKED)


@pytest.mark.parametrize("crate", CHECKED)
def test_no_import_cycle_between_files(workspace_root, crate):
    found = cycles(Crate(workspace_root / crate).edges())
    assert found == [], f"import cycles in {crate}: {found}"


def write(root, files):
    for path, text in files.items():
        f = root / "src" / path
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(textwrap.dedent(text))


def test_a_cycle_through_a_group_import_and_an_inline_path_is_found(tmp_path):
    write(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\n",
            "a/mod.rs": "pub mod inner;\nuse crate::{b::{self, Thing}};\npub fn f() {}\n",
            "a/inner.rs": "pub fn g() { crate::b::h(); }\n",
            "b.rs": "pub struct Thing;\npub fn h() { super::a::f(); }\n",
        },
    )
    g = Crate(tmp_path).edges()
    assert g[("a", "inner")] == {("b",)}
    assert cycles(g) == [[("a",), ("b",)]]


def test_facades_comments_and_tests_are_no_edges(tmp_path):
    write(
        tmp_path,
        {
            # The root re-exports its children; a child names the re-exported item of another.
            "lib.rs": "mod a;\nmod b;\npub use a::A;\npub use b::B;\n",
            "a.rs": "use crate::B;\npub struct A(B);\n",
            # A doc link, a string and a test block naming `a` are not imports.
            "b.rs": textwrap.dedent(
                """\
                /// See [`crate::a::A`].
                pub struct B;
                const S: &str = "crate::a::A";
                #[cfg(test)]
                mod tests {
                    use crate::a::A;
                }
                """
            ),
        },
    )
    g = Crate(tmp_path).edges()
    assert g[("a",)] == {("b",)}
    assert g[("b",)] == set()
    assert cycles(g) == []


def test_a_rename_and_a_name_containing_as_resolve_to_the_module_named(tmp_path):
    # `testcase` contains "as"; `b::f as g` is a rename. Neither may cut the path short (an
    # earlier version read `crate::testcase::X` as `crate::testc` and drew an edge to the root).
    write(
        tmp_path,
        {
            "lib.rs": "pub mod b;\npub mod testcase;\npub struct Root;\n",
            "testcase.rs": "pub struct CaseError;\n",
            "b.rs": "use crate::testcase::CaseError;\nuse crate::testcase::{CaseError as E};\n",
        },
    )
    g = Crate(tmp_path).edges()
    assert g[("b",)] == {("testcase",)}
