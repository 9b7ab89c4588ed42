#!/usr/bin/env python3
"""Runs one golden case: `wpc ARGS CASE.wp` (or `wpc ARGS -e EXPR`) in the
case's folder and compares stdout, stderr and the exit status with
CASE.expected. With WPCA_UPDATE_GOLDEN=1 it records CASE.expected instead.

Directives (first lines of the case):
  # args: --emit=tree            arguments for wpc
  # expr: e wr Z2 wr R wr Z4     compile this expression instead of the file
"""
import difflib
import os
import shlex
import subprocess
import sys


def main() -> int:
    if len(sys.argv) != 3:
        print("usage: run_golden.py WPC CASE.wp", file=sys.stderr)
        return 2
    wpc, case = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    folder, name = os.path.split(case)
    args, expr = [], None
    with open(case, "rb") as f:
        for raw in f.read().split(b"\n")[:5]:
            line = raw.decode("utf-8", errors="replace").strip()
            if line.startswith("# args:"):
                args = shlex.split(line[len("# args:"):])
            elif line.startswith("# expr:"):
                expr = line[len("# expr:"):].strip()
    command = [wpc] + args + (["-e", expr] if expr is not None else [name])
    run = subprocess.run(command, cwd=folder, capture_output=True, timeout=60)
    actual = (b"$ wpc " + " ".join(shlex.quote(a) for a in command[1:]).encode() + b"\n"
              + b"--- stdout\n" + run.stdout
              + b"--- stderr\n" + run.stderr
              + b"--- exit " + str(run.returncode).encode() + b"\n")
    expected_path = os.path.splitext(case)[0] + ".expected"
    if os.environ.get("WPCA_UPDATE_GOLDEN") == "1":
        with open(expected_path, "wb") as f:
            f.write(actual)
        print(f"recorded {expected_path}")
        return 0
    if not os.path.exists(expected_path):
        print(f"missing {expected_path}; record it with WPCA_UPDATE_GOLDEN=1", file=sys.stderr)
        return 1
    with open(expected_path, "rb") as f:
        expected = f.read()
    if expected == actual:
        return 0
    diff = difflib.unified_diff(
        expected.decode("utf-8", errors="replace").splitlines(keepends=True),
        actual.decode("utf-8", errors="replace").splitlines(keepends=True),
        fromfile=expected_path, tofile="actual")
    sys.stdout.writelines(diff)
    return 1


if __name__ == "__main__":
    sys.exit(main())
