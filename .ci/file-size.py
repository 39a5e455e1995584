#!/usr/bin/env python3
"""No Rust source file over 1,000 lines of code: lines that are neither blank nor comments,
before the file's first `#[cfg(test)]`. Test files (`tests.rs`, a crate's `tests/`) are left
out. Prints each file over the limit and exits 1 if there is one."""

import subprocess
import sys

LIMIT = 1000
files = subprocess.check_output(["git", "ls-files", "*.rs"], text=True).split()
over = []
for path in files:
    parts = path.split("/")
    if parts[-1] == "tests.rs" or "tests" in parts[:-1]:
        continue
    code = 0
    for line in open(path, encoding="utf-8"):
        if line.startswith("#[cfg(test)]"):
            break
        stripped = line.strip()
        if stripped and not stripped.startswith("//"):
            code += 1
    if code > LIMIT:
        over.append((code, path))
for code, path in sorted(over, reverse=True):
    print(f"{path}: {code} lines of code (at most {LIMIT})", file=sys.stderr)
sys.exit(1 if over else 0)
