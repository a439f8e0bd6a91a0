"""The test command builds ies.fmu (`cargo xtask fmu`: the xtask binary, then the fmu-plant
cdylib) before the whole workspace. Cargo gives a dependency the features of the packages a
build selects, so any crate whose features differ between those builds and the workspace's is
compiled twice, with everything above it. workspace-hack/Cargo.toml lists those crates with the
workspace's features; this test fails, naming them, when the list falls behind the dependencies.
The same holds apart for the host: the procedural macros, the build scripts and what they use
(syn above all) are resolved among themselves, and workspace-hack's build-dependencies list them."""

import pathlib
import re
import subprocess

import pytest


def features_of_the_test_command():
    """The features the test command (tests/run-all.sh, its `features=(...)` line) builds with."""
    script = (pathlib.Path(__file__).resolve().parent.parent / "run-all.sh").read_text()
    line = re.search(r"^features=\((?P<args>[^)]*)\)$", script, re.M)
    assert line, "tests/run-all.sh has no features=(...) line"
    return line["args"].split()


# What each build selects and which dependency edges it follows (the test build follows the
# dev-dependencies too). Procedural macros and build scripts are left out (`no-proc-macro`, no
# `build` edges): they are compiled for the host, and cargo unifies their features apart (the
# host half below).
WORKSPACE_SELECTION = ["--workspace", *features_of_the_test_command()]
WORKSPACE = [*WORKSPACE_SELECTION, "-e", "normal,dev,no-proc-macro"]
SINGLE = {
    "fmu-plant": ["-p", "fmu-plant", "-e", "normal,no-proc-macro"],
    "xtask": ["-p", "xtask", "-e", "normal,no-proc-macro"],
}


def cargo_tree(workspace_root, selection, prefix):
    """`cargo tree` of a build, each package as `name version|features`."""
    return subprocess.run(
        ["cargo", "tree", "--locked", *selection, "-f", "{p}|{f}", "--prefix", prefix],
        cwd=workspace_root,
        check=True,
        capture_output=True,
        text=True,
    ).stdout


def features(workspace_root, selection):
    """`{(crate, version): features}` of every dependency of a build, as cargo resolves them."""
    out = cargo_tree(workspace_root, selection, "none")
    found = {}
    for line in filter(None, out.splitlines()):
        package, _, feats = line.removesuffix(" (*)").partition("|")
        name, version = package.split()[:2]
        found[(name, version)] = frozenset(f for f in feats.split(",") if f)
    return found


@pytest.fixture(scope="module")
def workspace_features(workspace_root):
    return features(workspace_root, WORKSPACE)


@pytest.mark.parametrize("build", sorted(SINGLE))
def test_a_single_package_build_compiles_its_dependencies_as_the_workspace_does(
    workspace_root, workspace_features, build
):
    single = features(workspace_root, SINGLE[build])
    assert len(single) > 20, single
    differ = {
        f"{name} {version}: {sorted(feats)} here, {sorted(workspace_features.get((name, version), ()))} in the workspace"
        for (name, version), feats in single.items()
        if feats != workspace_features.get((name, version))
    }
    assert not differ, "add to workspace-hack/Cargo.toml:\n" + "\n".join(sorted(differ))


# The host half: `cargo tree --prefix indent` prints a `[build-dependencies]` header under the
# package whose build script uses what follows, and marks procedural macros `(proc-macro)`; every
# package below either is built for the host.
HEADER = re.compile(r"^(?P<pad>[ │├└─]*?)\[(?P<kind>[a-z-]+)\]$")
PACKAGE = re.compile(r"^(?P<pad>[ │├└─]*)(?P<name>[^ │├└─].*)$")


def host_packages(tree_text):
    """`{(crate, version): {features}}` of the packages an indented `cargo tree` builds for the host."""
    found = {}
    # (column of the package's name, built for the host, its children are build dependencies)
    stack = []
    for line in tree_text.splitlines():
        if not line.strip():
            stack.clear()
            continue
        header = HEADER.match(line)
        if header:
            column = len(header["pad"])
            while stack and stack[-1][0] > column:
                stack.pop()
            if stack and stack[-1][0] == column:
                stack[-1] = (column, stack[-1][1], header["kind"] == "build-dependencies")
            continue
        entry = PACKAGE.match(line)
        column = len(entry["pad"])
        while stack and stack[-1][0] >= column:
            stack.pop()
        package, _, feats = entry["name"].removesuffix(" (*)").partition("|")
        name, version = package.split()[:2]
        parent_host = bool(stack) and (stack[-1][1] or stack[-1][2])
        host = parent_host or "(proc-macro)" in package
        stack.append((column, host, False))
        if host:
            found.setdefault((name, version), set()).add(frozenset(f for f in feats.split(",") if f))
    return found


def host_features(workspace_root, selection):
    return host_packages(cargo_tree(workspace_root, selection, "indent"))


def test_the_host_parser_follows_build_scripts_and_procedural_macros():
    tree = "\n".join(
        [
            "app v0.1.0 (/src/app)|",
            "├── num-traits v0.2.19|std",
            "│   [build-dependencies]",
            "│   └── autocfg v1.5.1|",
            "├── derive-it v1.0.0 (proc-macro)|default",
            "│   └── syn v2.0.1|full",
            "└── serde v1.0.0|std",
            "[build-dependencies]",
            "└── cc v1.2.0|parallel",
            "[dev-dependencies]",
            "└── approx v0.5.1|std",
        ]
    )
    assert host_packages(tree) == {
        ("autocfg", "v1.5.1"): {frozenset()},
        ("derive-it", "v1.0.0"): {frozenset({"default"})},
        ("syn", "v2.0.1"): {frozenset({"full"})},
        ("cc", "v1.2.0"): {frozenset({"parallel"})},
    }


@pytest.mark.parametrize("build", sorted(SINGLE))
def test_a_single_package_build_compiles_its_host_dependencies_as_the_workspace_does(
    workspace_root, build
):
    workspace = host_features(workspace_root, [*WORKSPACE_SELECTION, "-e", "normal,build,dev"])
    single = host_features(workspace_root, [*SINGLE[build][:2], "-e", "normal,build"])
    assert any(name == "syn" for name, _ in single), sorted(single)
    differ = {
        f"{name} {version}: {sorted(map(sorted, feats))} here, {sorted(map(sorted, workspace.get((name, version), ())))} in the workspace"
        for (name, version), feats in single.items()
        if feats != workspace.get((name, version))
    }
    assert not differ, "add to workspace-hack's [build-dependencies]:\n" + "\n".join(sorted(differ))
