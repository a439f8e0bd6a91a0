"""The test command builds ies.fmu (`cargo xtask fmu`: the xtask binary, then the fmu-plant
cdylib) before the whole workspace. Cargo gives a dependency the features of the packages a
build selects, so any crate whose features differ between those builds and the workspace's is
compiled twice, with everything above it. workspace-hack/Cargo.toml lists those crates with the
workspace's features; this test fails, naming them, when the list falls behind the dependencies."""

import subprocess

import pytest

# What each build selects and which dependency edges it follows (the test build follows the
# dev-dependencies too). Procedural macros and build scripts are left out (`no-proc-macro`, no
# `build` edges): they are compiled for the host, and cargo unifies their features apart.
WORKSPACE = ["--workspace", "--features", "fmi-import/fmi-crate", "-e", "normal,dev,no-proc-macro"]
SINGLE = {
    "fmu-plant": ["-p", "fmu-plant", "-e", "normal,no-proc-macro"],
    "xtask": ["-p", "xtask", "-e", "normal,no-proc-macro"],
}


def features(workspace_root, selection):
    """`{(crate, version): features}` of every dependency of a build, as cargo resolves them."""
    out = subprocess.run(
        ["cargo", "tree", "--locked", *selection, "-f", "{p}|{f}", "--prefix", "none"],
        cwd=workspace_root,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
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
