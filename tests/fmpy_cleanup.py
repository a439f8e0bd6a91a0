"""Extracted FMU folders are removed after each test.

fmpy's `extract()` (and anything else that calls `tempfile.mkdtemp`) leaves a 7.5 MB folder of
ies.fmu in the system's temporary folder per call, about twenty per run of these tests. Test
modules that extract FMUs import `private_tmp_per_test`: each of their tests runs with Python's
temporary folder and `$TMPDIR` (inherited by the processes it starts: fmpy drivers, `ies`)
pointed at a fresh folder, removed with everything in it when the test ends."""
import contextlib
import os
import shutil
import tempfile

import pytest


@contextlib.contextmanager
def private_tmp():
    """A fresh temporary folder as the process's temporary folder until the block ends, then
    removed with its contents (the previous temporary folder restored)."""
    folder = tempfile.mkdtemp(prefix="ies-test-")
    saved_dir, saved_env = tempfile.tempdir, os.environ.get("TMPDIR")
    tempfile.tempdir = folder
    os.environ["TMPDIR"] = folder
    try:
        yield folder
    finally:
        tempfile.tempdir = saved_dir
        if saved_env is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = saved_env
        shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(autouse=True)
def private_tmp_per_test(tmp_path_factory):
    # pytest's own base folder (tmp_path) is fixed first, outside the folder removed below.
    tmp_path_factory.getbasetemp()
    with private_tmp() as folder:
        yield folder
