"""Architecture checks on the sources: no import cycle between the files of the controllers'
crate and of the harness (issue 17), and the checker itself finds the cycles it must find."""

import textwrap

import pytest

from module_graph import Crate, cycles

CHECKED = ["controllers", "harness"]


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
