#!/usr/bin/env python3
"""The dependency rules of docs/architecture.md, checked on the source tree.

1. No header or source under hal/ includes anything of sim/ (softwalk/sim/, softwalk/run/,
   softwalk/telemetry/, the sim/ folder's flat headers) or MuJoCo.
2. core/ includes only core/, the HAL interface (softwalk/hal/*.hpp directly under
   hal/include) and third-party headers; never MuJoCo, LCM or yaml-cpp outside core/yaml
   and core/src/config.
3. The MuJoCo-free libraries of sim/ (scenario, telemetry, run but its softwalk_run_sim files
   sim_backends, sim_episode, push_schedule and plant_changes) include
   no MuJoCo header and no header of the MuJoCo targets.
4. No include cycle between the project's files.
Exits 1 naming every violation."""
import os
import re
import sys

root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", ".."))
include_re = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')

# Where each project include path lives (the -I roots of the targets).
include_roots = [
    "core/include", "core/yaml/include", "hal/include", "hal/can/include", "hal/lcm/include",
    "sim/scenario/include", "sim/telemetry/include", "sim/world/include", "sim/mujoco_hal/include",
    "sim/run/include", "sim", "test/rig", "tools/robot", "tools/identify",
]
files = []
for top in ("core", "hal", "sim", "tools", "test"):
    for d, _, names in os.walk(os.path.join(root, top)):
        for n in names:
            if n.endswith((".hpp", ".cpp", ".h")):
                files.append(os.path.relpath(os.path.join(d, n), root))
fileset = set(files)


def resolve(including, target):
    """The project file an include names, or None for a third-party header."""
    local = os.path.normpath(os.path.join(os.path.dirname(including), target))
    if local in fileset:
        return local
    for r in include_roots:
        p = os.path.normpath(os.path.join(r, target))
        if p in fileset:
            return p
    return None


graph = {}
raw = {}
for f in files:
    deps, incs = [], []
    with open(os.path.join(root, f), encoding="utf-8", errors="replace") as fh:
        for line in fh:
            m = include_re.match(line)
            if m:
                incs.append(m.group(1))
                r = resolve(f, m.group(1))
                if r:
                    deps.append(r)
    graph[f] = deps
    raw[f] = incs

errors = []
mujoco_free_sim = ("sim/scenario/", "sim/telemetry/", "sim/run/")
mujoco_targets = ("sim/world/", "sim/mujoco_hal/", "sim/renderer", "sim/servo_emulator")
for f in files:
    for inc, dep in zip(raw[f], [resolve(f, i) for i in raw[f]]):
        if f.startswith("hal/"):
            if inc.startswith("mujoco/") or (dep and dep.startswith("sim/")):
                errors.append(f"{f}: hal/ must not include {inc} (simulator side)")
        if f.startswith("core/"):
            if inc.startswith(("mujoco/", "lcm/")) or inc.startswith("softwalk_lcm/"):
                errors.append(f"{f}: core/ must not include {inc}")
            if inc.startswith("yaml-cpp/") and not f.startswith(("core/yaml/", "core/src/config/")):
                errors.append(f"{f}: only the configuration code of core/ reads YAML ({inc})")
            if dep and not (dep.startswith("core/") or dep.startswith("hal/include/")):
                errors.append(f"{f}: core/ must not include {inc} ({dep})")
        if f.startswith(mujoco_free_sim) and not os.path.basename(f).startswith(("sim_backends", "sim_episode", "push_schedule", "plant_changes")):
            if inc.startswith("mujoco/") or (dep and dep.startswith(mujoco_targets)):
                errors.append(f"{f}: a MuJoCo-free library must not include {inc}")

# Cycles: depth-first search with colours.
WHITE, GREY, BLACK = 0, 1, 2
colour = {f: WHITE for f in files}
stack = []


def visit(f):
    colour[f] = GREY
    stack.append(f)
    for d in graph[f]:
        if colour.get(d) == GREY:
            cycle = stack[stack.index(d):] + [d]
            errors.append("include cycle: " + " -> ".join(cycle))
        elif colour.get(d) == WHITE:
            visit(d)
    stack.pop()
    colour[f] = BLACK


sys.setrecursionlimit(10000)
for f in files:
    if colour[f] == WHITE:
        visit(f)

if errors:
    print("\n".join(errors))
    print(f"{len(errors)} dependency rule violation(s) in {len(files)} files")
    sys.exit(1)
print(f"dependency rules hold: {len(files)} files, {sum(len(v) for v in graph.values())} project includes, no cycle")
