#!/usr/bin/env python3
"""Fails when the committed wplang/skills.json differs from the manifest that
the skill registry generates (wplang/include/wpca/wplang/standard_skills.hpp).

usage: check_skills_manifest.py TOOL GENERATED COMMITTED
  TOOL       wpca_skills_manifest; run afresh, writing GENERATED (build tree)
"""
import difflib
import subprocess
import sys

REGENERATE = ("regenerate it from the registry with\n"
              "  cmake --build build --target update_skills_json\n"
              "(or: build/bin/wpca_skills_manifest -o wplang/skills.json) and commit the result")


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    tool, generated_path, committed_path = sys.argv[1:]
    run = subprocess.run([tool, "-o", generated_path], capture_output=True, timeout=60)
    if run.returncode != 0:
        sys.stderr.write(run.stderr.decode("utf-8", errors="replace"))
        print(f"{tool} failed with exit status {run.returncode}", file=sys.stderr)
        return 1
    with open(generated_path, "rb") as f:
        generated = f.read()
    try:
        with open(committed_path, "rb") as f:
            committed = f.read()
    except OSError as e:
        print(f"cannot read {committed_path}: {e}; {REGENERATE}")
        return 1
    if generated == committed:
        return 0
    sys.stdout.writelines(difflib.unified_diff(
        committed.decode("utf-8", errors="replace").splitlines(keepends=True),
        generated.decode("utf-8", errors="replace").splitlines(keepends=True),
        fromfile=committed_path, tofile=generated_path + " (from the skill registry)"))
    print(f"\n{committed_path} differs from the manifest generated from the skill registry; {REGENERATE}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
