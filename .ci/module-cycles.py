#!/usr/bin/env python3
"""Import cycles between the top-level modules of each crate: a module that names `crate::b`
depends on `b`. Prints every cycle found and exits 1 if there is one. Tests (`tests.rs`, a
`#[cfg(test)] mod tests` block, public or not) are left out: a test may reach anywhere in its
crate."""

import json
import os
import re
import subprocess
import sys

meta = json.loads(subprocess.check_output(["cargo", "metadata", "--no-deps", "--format-version", "1"]))
cycles = []
for package in meta["packages"]:
    src = os.path.join(os.path.dirname(package["manifest_path"]), "src")
    if not os.path.isdir(src):
        continue
    graph = {}
    for dirpath, _, files in os.walk(src):
        for name in files:
            if not name.endswith(".rs") or name == "tests.rs":
                continue
            path = os.path.join(dirpath, name)
            rel = os.path.relpath(path, src)
            top = rel.split(os.sep)[0].removesuffix(".rs")
            if top in ("lib", "main", "mod"):
                continue
            text = open(path, encoding="utf-8").read()
            text = re.split(r"#\[cfg\(test\)\]\s*(?:pub(?:\([^)]*\))?\s+)?mod tests", text)[0]
            text = "\n".join(line.split("//")[0] for line in text.splitlines())
            used = set(re.findall(r"\bcrate::([a-z_][a-z0-9_]*)", text))
            used |= {m for group in re.findall(r"\bcrate::\{([^}]*)\}", text)
                     for m in re.findall(r"\b([a-z_][a-z0-9_]*)\b", group)}
            graph.setdefault(top, set()).update(u for u in used if u != top)
    # Tarjan's strongly connected components.
    index, low, stack, on, order = {}, {}, [], set(), [0]
    def visit(v):
        index[v] = low[v] = order[0]
        order[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append((package["name"], sorted(component)))
    for v in list(graph):
        if v not in index:
            visit(v)
for crate, modules in cycles:
    print(f"import cycle in crate {crate}: {', '.join(modules)}", file=sys.stderr)
sys.exit(1 if cycles else 0)
