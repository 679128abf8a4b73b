#!/usr/bin/env python3
"""Checks that the core is safe to call from several tasks at once and bounds its stack.

    python3 tools/check_core.py BUILD_DIR [--stack-limit BYTES]

BUILD_DIR holds the core's objects compiled with ``-fcallgraph-info=su`` (``make check``
does it). Two checks, each failing with one line per finding:

1. No writable static or global data: every object's symbols (``nm``) are scanned for
   .data, .bss and common entries (nm types b, B, d, D, C, G, S, V). Constant tables
   (r, R) are fine.
2. The worst stack depth of every public function, over gcc's call graph with each
   function's own frame: a cycle (recursion) fails, an unbounded (dynamic) frame fails,
   and the deepest chain must stay within --stack-limit, the bound stated in starsieve.h.
   The one indirect call of the core (ss_cap_runs' visitor) is taken as a call to every
   visitor handed to ss_cap_runs in the sources.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

WRITABLE = set("bBdDCGSV")
VISITORS = re.compile(r"ss_cap_runs\([^;]*?,\s*(\w+)\s*,\s*[&\w]+\s*\)\s*;", re.S)


def writable_statics(objects):
    found = []
    for obj in objects:
        out = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            parts = line.split()
            if len(parts) >= 2 and parts[-2] in WRITABLE:
                found.append(f"{obj.name}: writable static or global {parts[-1]!r} (nm type {parts[-2]})")
    return found


def call_graph(ci_files):
    """(frame bytes by node, callees by node, public names), from gcc's .ci files."""
    frame, calls, public = {}, {}, set()
    node = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
    edge = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    for ci in ci_files:
        text = ci.read_text()
        for title, label in node.findall(text):
            m = re.search(r"\\n(\d+) bytes \(([^)]*)\)", label)
            if m:
                if "dynamic" in m.group(2) and "bounded" not in m.group(2):
                    raise SystemExit(f"{ci.name}: {title}: a stack frame of unbounded size ({m.group(2)})")
                frame[title] = int(m.group(1))
                if ":" not in title:
                    public.add(title)
        for src, dst in edge.findall(text):
            calls.setdefault(src, []).append(dst)
    return frame, calls, public


def resolve(name, frame):
    """A call target's node: itself, or the one static function of that name (gcc names clones name.x)."""
    if name in frame:
        return name
    hits = [k for k in frame if k.split(":")[-1].split(".")[0] == name]
    return hits[0] if len(hits) == 1 else None


def deepest(frame, calls, visitors):
    memo, path = {}, []

    def depth(n):
        if n in memo:
            return memo[n]
        if n in path:
            raise SystemExit("recursion: " + " -> ".join(p.split(":")[-1] for p in path[path.index(n):] + [n]))
        path.append(n)
        worst = 0
        for callee in calls.get(n, []):
            targets = visitors if callee == "__indirect_call" else [callee]
            for t in targets:
                r = resolve(t, frame)
                if r is not None:  # a libm or libc call: not the core's
                    worst = max(worst, depth(r))
        path.pop()
        memo[n] = frame[n] + worst
        return memo[n]

    return depth


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build")
    ap.add_argument("--stack-limit", type=int, default=16384)
    ap.add_argument("--src", default=str(Path(__file__).resolve().parents[1] / "src"))
    a = ap.parse_args(argv)
    build = Path(a.build)
    objects = sorted(build.glob("ss_*.o"))
    ci_files = sorted(build.glob("ss_*.ci"))
    if not objects or len(ci_files) != len(objects):
        raise SystemExit(f"{build}: needs every core object with its .ci file (make check)")
    problems = writable_statics(objects)
    frame, calls, public = call_graph(ci_files)
    visitors = sorted({v for f in Path(a.src).glob("*.c") for v in VISITORS.findall(f.read_text())})
    depth = deepest(frame, calls, visitors)
    worst = max(public, key=depth)
    for name in sorted(public):
        if depth(name) > a.stack_limit:
            problems.append(f"{name}: {depth(name)} bytes of stack at most, above the stated {a.stack_limit}")
    for p in problems:
        print(p)
    if problems:
        return 1
    print(f"no writable static in {len(objects)} objects; deepest stack {depth(worst)} bytes ({worst}), "
          f"limit {a.stack_limit}; visitors {', '.join(visitors)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
