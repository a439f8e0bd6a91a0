"""Shared fixtures for the cross-tool tests.

The Rust artefacts are built once per session with cargo. The `ies` binary is built with the
dev profile, whose dependencies are optimized (workspace Cargo.toml), so it shares the build of
`cargo test` instead of compiling the whole dependency tree a second time in release mode.
"""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _target_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


@pytest.fixture(scope="session")
def workspace_root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def ies_bin() -> pathlib.Path:
    """The `ies` command line."""
    subprocess.run(
        ["cargo", "build", "--quiet", "-p", "harness", "--bin", "ies"],
        cwd=ROOT,
        check=True,
    )
    path = _target_dir() / "debug" / "ies"
    assert path.is_file(), f"cargo did not produce {path}"
    return path


@pytest.fixture(scope="session")
def ies_fmu() -> pathlib.Path:
    """`target/fmu/ies.fmu`, built and packed by `cargo xtask fmu` (release cdylib)."""
    subprocess.run(["cargo", "xtask", "fmu"], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    path = _target_dir() / "fmu" / "ies.fmu"
    assert path.is_file(), f"cargo xtask fmu did not produce {path}"
    return path
