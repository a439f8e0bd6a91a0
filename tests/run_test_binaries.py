#!/usr/bin/env python3
"""Runs the workspace's Rust test binaries side by side, as `cargo test` would one at a time.

    cargo test --workspace --no-run --message-format=json-render-diagnostics > build.json
    python3 tests/run_test_binaries.py build.json [--jobs 2] [--skip-benches] [--one-at-a-time REGEX]

`cargo test` runs its test binaries one after another; many of them end with one long test on
one thread while the other core idles. Here `--jobs` binaries run at once, each as cargo runs
it: in its package's folder, with `CARGO_MANIFEST_DIR` and `CARGO_PKG_NAME` set and the
libraries of the build on the library path. Binaries whose `package/target` matches
`--one-at-a-time` never run beside each other (the HELICS federations: see tests/run-all.sh).
The longest binaries of the last run start first (their times are kept in the build folder; a
new build orders them by tests/test_binary_times.json).

Each binary's output is printed whole when it ends, with its time; the exit status is non-zero
when any binary failed, and the failures are listed again at the end.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Binary:
    """One test executable of the build."""

    package: str
    target: str
    kind: str
    executable: Path
    manifest_dir: Path

    @property
    def label(self) -> str:
        return f"{self.package}/{self.target}" + ("" if self.kind == "test" else f" ({self.kind})")


def read_build(path: Path) -> tuple[list[Binary], list[str]]:
    """The test executables and the native library folders of a `--message-format=json` build."""
    binaries: list[Binary] = []
    lib_dirs: list[str] = []
    for line in path.read_text().splitlines():
        if not line.startswith("{"):
            continue
        msg = json.loads(line)
        reason = msg.get("reason")
        if reason == "compiler-artifact" and msg.get("executable") and msg["profile"]["test"]:
            target = msg["target"]
            manifest = Path(msg["manifest_path"])
            package = msg["package_id"]
            # "path+file:///.../harness#0.1.0" or "harness 0.1.0 (path+file://...)".
            name = re.split(r"[ #@]", package.rsplit("/", 1)[-1])[0]
            binaries.append(
                Binary(
                    package=name,
                    target=target["name"],
                    kind="/".join(target["kind"]),
                    executable=Path(msg["executable"]),
                    manifest_dir=manifest.parent,
                )
            )
        elif reason == "build-script-executed":
            for p in msg.get("linked_paths", []):
                lib_dirs.append(p.split("=", 1)[-1])
    return binaries, lib_dirs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("build", type=Path, help="JSON messages of `cargo test --no-run`")
    parser.add_argument("--jobs", type=int, default=2, help="binaries at once (at least 1)")
    parser.add_argument(
        "--skip-benches",
        action="store_true",
        help="do not run the benchmark targets' test builds (built for their lints only)",
    )
    parser.add_argument(
        "--one-at-a-time",
        default=None,
        help="regular expression on package/target: these never run beside each other",
    )
    args = parser.parse_args()
    if args.jobs < 1:
        parser.error(f"--jobs {args.jobs} must be at least 1")
    binaries, lib_dirs = read_build(args.build)
    if args.skip_benches:
        binaries = [b for b in binaries if b.kind != "bench"]
    if not binaries:
        print(f"run_test_binaries: no test executable in {args.build}", file=sys.stderr)
        return 1
    serial = re.compile(args.one_at_a_time) if args.one_at_a_time else None

    # Longest first, from the times of the last run (kept beside the executables), or on a new
    # build from tests/test_binary_times.json (one run's times, committed).
    times_file = binaries[0].executable.parent.parent / ".test-binary-times.json"
    last = {}
    for source in (times_file, Path(__file__).with_name("test_binary_times.json")):
        try:
            last = json.loads(source.read_text())
            break
        except (OSError, ValueError):
            continue
    pending = sorted(binaries, key=lambda b: -float(last.get(b.label, 0.0)))

    deps = {str(b.executable.parent) for b in binaries}
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        [*sorted(deps), *dict.fromkeys(lib_dirs), env.get("LD_LIBRARY_PATH", "")]
    ).rstrip(os.pathsep)

    lock = threading.Lock()
    serial_busy = False
    failed: list[tuple[Binary, str]] = []
    took: dict[str, float] = {}
    start_all = time.monotonic()

    def one_at_a_time(b: Binary) -> bool:
        return bool(serial and serial.search(f"{b.package}/{b.target}"))

    def next_binary() -> Binary | None:
        nonlocal serial_busy
        with lock:
            for i, b in enumerate(pending):
                if one_at_a_time(b):
                    if serial_busy:
                        continue
                    serial_busy = True
                return pending.pop(i)
            return None

    def run(b: Binary) -> None:
        nonlocal serial_busy
        started = time.monotonic()
        proc = subprocess.run(
            [str(b.executable)],
            cwd=b.manifest_dir,
            env={**env, "CARGO_MANIFEST_DIR": str(b.manifest_dir), "CARGO_PKG_NAME": b.package},
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
        )
        seconds = time.monotonic() - started
        with lock:
            if one_at_a_time(b):
                serial_busy = False
            took[b.label] = seconds
            status = "ok" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
            print(f"== {b.label}: {status} in {seconds:.1f} s", flush=True)
            print(proc.stdout, end="" if proc.stdout.endswith("\n") else "\n", flush=True)
            if proc.returncode != 0:
                failed.append((b, proc.stdout))

    def worker() -> None:
        while True:
            with lock:
                if not pending:
                    return
            b = next_binary()
            if b is None:
                # Only binaries that wait for the one running in their group are left.
                time.sleep(0.2)
                continue
            run(b)

    threads = [threading.Thread(target=worker) for _ in range(min(args.jobs, len(binaries)))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()

    try:
        times_file.write_text(json.dumps(took, indent=1, sort_keys=True) + "\n")
    except OSError:
        pass
    print(
        f"run_test_binaries: {len(binaries)} binaries, {len(failed)} failed, "
        f"{time.monotonic() - start_all:.1f} s with {args.jobs} at a time"
    )
    for b, _ in failed:
        print(f"FAILED: {b.label} ({b.executable})", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
