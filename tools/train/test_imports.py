#!/usr/bin/env python3
"""The training tools' modules import each other without a cycle (every
import, at module level or inside a function, among the .py files of this
folder): each concept has one home, and a module can be read, tested and
imported without the ones that use it.

  test_imports.py        (exit 0: ok; else the cycle, module by module)
"""
from __future__ import annotations

import ast
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent


def graph() -> dict[str, set[str]]:
    local = {p.stem for p in HERE.glob("*.py")}
    g = {}
    for p in HERE.glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(p.read_text(), str(p))):
            if isinstance(node, ast.Import):
                deps |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                deps.add(node.module.split(".")[0])
        g[p.stem] = (deps & local) - {p.stem}
    return g


def find_cycle(g: dict[str, set[str]]) -> list[str] | None:
    state = {}  # 1: on the current path, 2: done

    def visit(n, path):
        state[n] = 1
        for d in sorted(g[n]):
            if state.get(d) == 1:
                return path[path.index(d):] + [d]
            if d not in state:
                c = visit(d, path + [d])
                if c:
                    return c
        state[n] = 2
        return None

    for n in sorted(g):
        if n not in state:
            c = visit(n, [n])
            if c:
                return c
    return None


def main() -> int:
    g = graph()
    cycle = find_cycle(g)
    if cycle:
        print("test_imports: FAIL: import cycle " + " -> ".join(cycle))
        return 1
    print("test_imports: ok: %d modules, no import cycle" % len(g))
    return 0


if __name__ == "__main__":
    sys.exit(main())
