#!/usr/bin/python3
"""softwalk-campaign: campaigns of softwalk-sim episodes on GNU parallel or a Slurm job array.

A campaign spec (config/campaigns/README.md) expands into N independent tasks; task i is a
pure function of the spec and i: one softwalk-sim run (scenario, seed, --set overrides,
variant arguments). Each task writes its summary and a status record into DIR/tasks/NNNNN/
atomically (temporary file, then rename), so that a campaign interrupted while tasks run
resumes with the same command and redoes only the unfinished tasks. The aggregation writes
DIR/results.csv, DIR/results.md and the plots the spec declares.

Exit codes: 0 done, 1 some tasks are not done (errors or interrupted: rerun to resume),
2 usage or configuration error (the spec, or a task that softwalk-sim refused).
"""
import hashlib
import itertools
import json
import math
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import time

# yaml, argparse, csv and matplotlib are imported where they are used: a task (--task) whose
# campaign.json matches the spec starts without them (about 0.1 s less per task).

PROG = "softwalk-campaign"
EXIT_OK, EXIT_INCOMPLETE, EXIT_USAGE, EXIT_TASK_ERROR = 0, 1, 2, 3
FORMAT = "softwalk-campaign/1"
# Summary keys that measure the machine, not the run: they differ between two runs of the
# same task; everything else in a summary is a pure function of the task.
WALL_CLOCK_KEYS = ("wall_time_s", "realtime_factor", "physics_wall_time_s")
WALL_CLOCK_PREFIXES = ("tick_time_",)
RESERVED = {"index", "scenario", "seed", "variant", "result", "exit_code", "task_wall_s"}
NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
VARIANT_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")
KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*)*$")
TEMPLATE_RE = re.compile(r"\$\{([^}]*)\}")
NUMBER_RE = re.compile(r"^[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?$")
MANAGED_ARGS = {"--scenario", "--seed", "--summary", "--quiet", "-q", "--set", "--help", "-h",
                "--bridge", "--lcm-url"}
DEFAULT_SLURM = {"time": "00:30:00", "mem": "2G", "cpus_per_task": 1, "throttle": 100}


class SpecError(Exception):
    """A usage or configuration error: one line, exit code 2."""


class Interrupted(Exception):
    pass


def describe(value):
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# ---------------------------------------------------------------- values and templating

def to_flow_yaml(v):
    """A value as one line of flow YAML for softwalk-sim --set (strings always quoted, so
    that "-omega" or "1.0" stay strings)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(to_flow_yaml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))}: {to_flow_yaml(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as YAML")


def label_of(v):
    """The short text of an axis value: a mapping's label (or name), a number, a string."""
    if isinstance(v, dict):
        for k in ("label", "name"):
            if k in v and not isinstance(v[k], (dict, list)):
                return label_of(v[k])
        return json.dumps({k: x for k, x in v.items() if k != "set"}, separators=(",", ":"))
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.12g}"
    if isinstance(v, (list, tuple)):
        return json.dumps(v, separators=(",", ":"))
    return str(v)


def clean_number(x):
    if isinstance(x, float):
        return float(f"{x:.12g}")
    return x


def resolve_ref(ref, env, where):
    parts = ref.split(".")
    if parts[0] not in env:
        raise SpecError(f"{where}: ${{{ref}}}: expected a reference to one of "
                        f"{', '.join(sorted(env))}, got '{parts[0]}'")
    v = env[parts[0]]
    for p in parts[1:]:
        if not isinstance(v, dict) or p not in v:
            raise SpecError(f"{where}: ${{{ref}}}: expected a field of {parts[0]}'s values, "
                            f"got '{p}' (value {describe(v)})")
        v = v[p]
    return v


def evaluate(expr, env, where):
    """${EXPR}: a reference (axis, axis.field, seed, variant, scenario), a number, or a
    product of those with '*' (a number times a list of numbers scales each element)."""
    factors = [f.strip() for f in expr.split("*")]
    if any(not f for f in factors):
        raise SpecError(f"{where}: ${{{expr}}}: expected REF or REF * NUMBER ..., got an empty factor")
    values = []
    for f in factors:
        if NUMBER_RE.match(f):
            values.append(float(f) if any(c in f for c in ".eE") else int(f))
        elif re.match(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$", f):
            values.append(resolve_ref(f, env, where))
        else:
            raise SpecError(f"{where}: ${{{expr}}}: expected a reference or a number, got '{f}'")
    if len(values) == 1:
        return values[0]
    result = 1
    for v in values:
        if is_number(v):
            result = [x * v for x in result] if isinstance(result, list) else result * v
        elif isinstance(v, list) and all(is_number(x) for x in v):
            if isinstance(result, list):
                raise SpecError(f"{where}: ${{{expr}}}: expected at most one list factor, got two")
            result = [x * result for x in v]
        else:
            raise SpecError(f"{where}: ${{{expr}}}: expected numbers or a list of numbers to "
                            f"multiply, got {describe(v)}")
    if isinstance(result, list):
        return [clean_number(x) for x in result]
    return clean_number(result)


def substitute(v, env, where):
    """Templating of a value of `set:`: a string that is exactly ${EXPR} becomes the value
    of EXPR with its type (a number, a list, a mapping); ${...} inside a longer string is
    replaced by the text of the value; $${ is a literal ${."""
    if isinstance(v, dict):
        return {k: substitute(x, env, f"{where}.{k}") for k, x in v.items()}
    if isinstance(v, list):
        return [substitute(x, env, f"{where}[{i}]") for i, x in enumerate(v)]
    if not isinstance(v, str) or "${" not in v:
        return v
    protected = v.replace("$${", "\0")
    m = re.fullmatch(r"\$\{([^}]*)\}", protected)
    if m:
        return evaluate(m.group(1), env, where)

    def text(mm):
        val = evaluate(mm.group(1), env, where)
        return label_of(val)

    return TEMPLATE_RE.sub(text, protected).replace("\0", "${")


# ---------------------------------------------------------------- the spec

class Spec:
    def __init__(self, path):
        self.path = os.path.abspath(path)
        self.file = path
        self.dir = os.path.dirname(self.path)
        self.raw_text = None

    def err(self, key, expected, got=None, has_got=True):
        msg = f"{self.file}: {key}: expected {expected}"
        if has_got:
            msg += f", got {describe(got)}"
        return SpecError(msg)

    def unknown(self, key, known):
        return SpecError(f"{self.file}: {key}: unknown key (expected one of: "
                         f"{', '.join(sorted(known))})")

    def load(self):
        import yaml
        try:
            with open(self.path, encoding="utf-8") as f:
                self.raw_text = f.read()
        except OSError as e:
            raise SpecError(f"{self.file}: cannot read the spec ({e.strerror})")
        self.sha256 = hashlib.sha256(self.raw_text.encode()).hexdigest()
        try:
            doc = yaml.safe_load(self.raw_text)
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            problem = getattr(e, "problem", None) or str(e).splitlines()[0]
            raise SpecError(f"{self.file}: not valid YAML{where}: {problem}")
        if not isinstance(doc, dict):
            raise self.err("(top level)", "a mapping with name, scenarios, seeds", doc)
        known = {"name", "description", "scenarios", "scenario", "seeds", "set", "variants",
                 "grid", "plots", "threshold", "slurm"}
        for k in doc:
            if k not in known:
                raise self.unknown(str(k), known)
        name = doc.get("name")
        if not isinstance(name, str) or not VARIANT_RE.match(name):
            raise self.err("name", "a campaign name (letters, digits, _ . + -)", name)
        self.name = name
        self.description = doc.get("description", "")
        self.scenarios = self._scenarios(doc)
        self.seeds = self._seeds(doc.get("seeds"))
        self.set = self._set(doc.get("set", {}), "set")
        self.variants = self._variants(doc.get("variants"))
        self.axes = self._grid(doc.get("grid", []))
        self.dims = ["scenario", "variant"] + [a["name"] for a in self.axes]
        self._check_axes_used(doc)
        self.plots = self._plots(doc.get("plots", []))
        self.thresholds = self._thresholds(doc.get("threshold"))
        self.slurm = self._slurm(doc.get("slurm", {}))
        # Check every template now, before anything runs.
        self.tasks = self.expand()
        return self

    def _scenarios(self, doc):
        if "scenario" in doc and "scenarios" in doc:
            raise self.err("scenario", "either scenario or scenarios, not both", has_got=False)
        key = "scenarios" if "scenarios" in doc else "scenario"
        v = doc.get(key)
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not v:
            raise self.err("scenarios", "a list of scenario files (relative to the spec)", v)
        out = []
        for i, s in enumerate(v):
            if not isinstance(s, str) or not s:
                raise self.err(f"scenarios[{i}]", "a path to a scenario YAML", s)
            p = os.path.normpath(os.path.join(self.dir, s))
            if not os.path.isfile(p):
                raise self.err(f"scenarios[{i}]", "an existing scenario file (relative to the spec)",
                               s)
            with open(p, "rb") as f:
                sha = hashlib.sha256(f.read()).hexdigest()
            stem = os.path.splitext(os.path.basename(s))[0]
            if any(o["name"] == stem for o in out):
                raise self.err(f"scenarios[{i}]", "scenario files with distinct names", s)
            out.append({"name": stem, "file": s, "path": p, "sha256": sha})
        return out

    def _seeds(self, v):
        if isinstance(v, dict):
            extra = set(v) - {"first", "count"}
            if extra:
                raise self.unknown(f"seeds.{sorted(extra)[0]}", {"first", "count"})
            first, count = v.get("first", 0), v.get("count")
            if not isinstance(first, int) or isinstance(first, bool) or first < 0:
                raise self.err("seeds.first", "an integer >= 0", first)
            if not isinstance(count, int) or isinstance(count, bool) or not 1 <= count <= 1000000:
                raise self.err("seeds.count", "an integer in [1, 1000000]", count)
            return list(range(first, first + count))
        if isinstance(v, int) and not isinstance(v, bool):
            v = [v]
        if not isinstance(v, list) or not v:
            raise self.err("seeds", "a list of seeds or {first: N, count: K}", v)
        for i, s in enumerate(v):
            if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < 2 ** 32:
                raise self.err(f"seeds[{i}]", "an integer in [0, 2^32)", s)
        if len(set(v)) != len(v):
            raise self.err("seeds", "distinct seeds", v)
        return list(v)

    def _set(self, v, key):
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise self.err(key, "a mapping of KEY.PATH: VALUE overrides", v)
        for k in v:
            if not isinstance(k, str) or not KEY_RE.match(k):
                raise self.err(f"{key}", "override keys as dotted paths (a.b, a.b[2].c)", k)
        return dict(v)

    def _variants(self, v):
        if v is None:
            return [{"name": "default", "set": {}, "args": [], "implicit": True}]
        if not isinstance(v, list) or not v:
            raise self.err("variants", "a non-empty list of {name, set, args}", v)
        out = []
        for i, x in enumerate(v):
            key = f"variants[{i}]"
            if not isinstance(x, dict):
                raise self.err(key, "a mapping {name, set, args}", x)
            extra = set(x) - {"name", "set", "args", "description"}
            if extra:
                raise self.unknown(f"{key}.{sorted(extra)[0]}", {"name", "set", "args", "description"})
            n = x.get("name")
            if not isinstance(n, str) or not VARIANT_RE.match(n):
                raise self.err(f"{key}.name", "a variant name (letters, digits, _ . + -)", n)
            if any(o["name"] == n for o in out):
                raise self.err(f"{key}.name", "distinct variant names", n)
            args = x.get("args", [])
            if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
                raise self.err(f"{key}.args", "a list of softwalk-sim arguments (strings)", args)
            for a in args:
                if a.split("=")[0] in MANAGED_ARGS:
                    raise self.err(f"{key}.args", "softwalk-sim options other than "
                                   "--scenario --seed --set --summary --quiet (the campaign sets "
                                   "those)", a)
            out.append({"name": n, "set": self._set(x.get("set", {}), f"{key}.set"),
                        "args": list(args), "description": x.get("description", "")})
        return out

    def _grid(self, v):
        if v is None:
            return []
        if not isinstance(v, list):
            raise self.err("grid", "a list of axes {name, values, set}", v)
        out = []
        for i, a in enumerate(v):
            key = f"grid[{i}]"
            if not isinstance(a, dict):
                raise self.err(key, "an axis {name, values, set}", a)
            extra = set(a) - {"name", "values", "set", "description"}
            if extra:
                raise self.unknown(f"{key}.{sorted(extra)[0]}", {"name", "values", "set", "description"})
            n = a.get("name")
            if not isinstance(n, str) or not NAME_RE.match(n) or n in RESERVED:
                raise self.err(f"{key}.name", "an identifier, not one of "
                               + ", ".join(sorted(RESERVED)), n)
            if any(o["name"] == n for o in out):
                raise self.err(f"{key}.name", "distinct axis names", n)
            vals = a.get("values")
            if not isinstance(vals, list) or not vals:
                raise self.err(f"{key}.values", "a non-empty list of values", vals)
            cases = []
            for j, val in enumerate(vals):
                if isinstance(val, dict) and "set" in val:
                    cases.append(self._set(val["set"], f"{key}.values[{j}].set"))
                else:
                    cases.append({})
            labels = [label_of(x) for x in vals]
            if len(set(labels)) != len(labels):
                raise self.err(f"{key}.values", "values with distinct labels", labels)
            aset = self._set(a.get("set", {}), f"{key}.set")
            out.append({"name": n, "values": vals, "labels": labels, "set": aset, "cases": cases,
                        "numeric": all(is_number(x) for x in vals),
                        "description": a.get("description", "")})
        return out

    def _check_axes_used(self, doc):
        """An axis must change the tasks: set something itself, have values with set:, or be
        referenced in a template (a magnitude used by a direction axis)."""
        refs = set()

        def scan(v):
            if isinstance(v, dict):
                for x in v.values():
                    scan(x)
            elif isinstance(v, list):
                for x in v:
                    scan(x)
            elif isinstance(v, str):
                for m in TEMPLATE_RE.finditer(v.replace("$${", "")):
                    refs.update(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", m.group(1).split(".")[0]
                                           if "*" not in m.group(1) else m.group(1)))
        scan(self.set)
        for v in self.variants:
            scan(v["set"])
            scan(v["args"])
        for a in self.axes:
            scan(a["set"])
            scan(a["cases"])
        for i, a in enumerate(self.axes):
            if not a["set"] and not any(a["cases"]) and a["name"] not in refs:
                raise self.err(f"grid[{i}].set", f"overrides for axis '{a['name']}' (set:, set: in "
                               "its values, or a ${" + a["name"] + "} in another axis' set)",
                               has_got=False)

    def _dim(self, key, v, allow_none=True):
        if v is None and allow_none:
            return None
        if v not in self.dims:
            raise self.err(key, "one of " + ", ".join(self.dims), v)
        return v

    def _plots(self, v):
        if not isinstance(v, list):
            raise self.err("plots", "a list of {name, x, series, facet, y}", v)
        out = []
        for i, p in enumerate(v):
            key = f"plots[{i}]"
            if not isinstance(p, dict):
                raise self.err(key, "a plot {name, x, series, facet, y}", p)
            extra = set(p) - {"name", "x", "series", "facet", "y", "title"}
            if extra:
                raise self.unknown(f"{key}.{sorted(extra)[0]}", {"name", "x", "series", "facet", "y",
                                                                  "title"})
            name = p.get("name", f"plot{i}")
            if not isinstance(name, str) or not VARIANT_RE.match(name):
                raise self.err(f"{key}.name", "a file name stem (letters, digits, _ . + -)", name)
            if any(o["name"] == name for o in out):
                raise self.err(f"{key}.name", "distinct plot names", name)
            x = self._dim(f"{key}.x", p.get("x"), allow_none=False)
            series = self._dim(f"{key}.series", p.get("series"))
            facet = self._dim(f"{key}.facet", p.get("facet"))
            used = [d for d in (x, series, facet) if d]
            if len(set(used)) != len(used):
                raise self.err(key, "x, series and facet on different dimensions", used)
            y = p.get("y", "success_rate")
            if y == "success_rate":
                y = {"stat": "success_rate", "key": "completed"}
            elif (isinstance(y, dict) and len(y) == 1 and next(iter(y)) in ("mean", "median")
                  and isinstance(next(iter(y.values())), str)):
                stat, k = next(iter(y.items()))
                y = {"stat": stat, "key": k}
            else:
                raise self.err(f"{key}.y", "success_rate, {mean: SUMMARY_KEY} or "
                               "{median: SUMMARY_KEY}", y)
            out.append({"name": name, "x": x, "series": series, "facet": facet, "y": y,
                        "title": p.get("title", "")})
        return out

    def _thresholds(self, v):
        if v is None:
            return []
        items = v if isinstance(v, list) else [v]
        out = []
        for i, t in enumerate(items):
            key = "threshold" if not isinstance(v, list) else f"threshold[{i}]"
            if not isinstance(t, dict) or set(t) - {"axis", "rate"}:
                raise self.err(key, "{axis: AXIS, rate: 0.95}", t)
            axis = t.get("axis")
            ax = next((a for a in self.axes if a["name"] == axis), None)
            if ax is None:
                raise self.err(f"{key}.axis", "a grid axis: " + ", ".join(
                    a["name"] for a in self.axes), axis)
            if not ax["numeric"]:
                raise self.err(f"{key}.axis", f"an axis of numbers ('{axis}' has other values)",
                               ax["labels"])
            rate = t.get("rate", 0.95)
            if not is_number(rate) or not 0 < rate <= 1:
                raise self.err(f"{key}.rate", "a success rate in (0, 1]", rate)
            out.append({"axis": axis, "rate": float(rate)})
        return out

    def _slurm(self, v):
        if not isinstance(v, dict):
            raise self.err("slurm", "a mapping {time, mem, cpus_per_task, throttle, partition, "
                           "account, extra}", v)
        known = {"time", "mem", "cpus_per_task", "throttle", "partition", "account", "extra"}
        extra = set(v) - known
        if extra:
            raise self.unknown(f"slurm.{sorted(extra)[0]}", known)
        out = dict(DEFAULT_SLURM)
        out.update(v)
        if not isinstance(out["time"], str) or not re.match(r"^(\d+-)?\d+(:\d\d){0,2}$", out["time"]):
            raise self.err("slurm.time", "a Slurm time such as \"00:30:00\" (quoted)", out["time"])
        if not isinstance(out["mem"], str) or not re.match(r"^\d+[KMGT]?$", out["mem"]):
            raise self.err("slurm.mem", "a Slurm memory such as \"2G\"", out["mem"])
        for k in ("cpus_per_task", "throttle"):
            if not isinstance(out[k], int) or isinstance(out[k], bool) or out[k] < 1:
                raise self.err(f"slurm.{k}", "an integer >= 1", out[k])
        for k in ("partition", "account"):
            if k in out and (not isinstance(out[k], str) or not re.match(r"^[\w.,-]+$", out[k])):
                raise self.err(f"slurm.{k}", "a name", out[k])
        ex = out.get("extra", [])
        if not isinstance(ex, list) or not all(isinstance(x, str) and x.startswith("--") for x in ex):
            raise self.err("slurm.extra", "a list of sbatch options such as \"--qos=short\"", ex)
        return out

    # ------------------------------------------------------------ expansion

    def expand(self):
        """Tasks in a fixed order: scenario, variant, grid cell (axes in order), seed."""
        tasks = []
        cells = list(itertools.product(*[range(len(a["values"])) for a in self.axes]))
        for sc in self.scenarios:
            for var in self.variants:
                for cell in cells:
                    env_base = {"scenario": sc["name"], "variant": var["name"]}
                    axes, labels = {}, {}
                    for a, j in zip(self.axes, cell):
                        val = a["values"][j]
                        if isinstance(val, dict):
                            val = {k: x for k, x in val.items() if k != "set"}
                        env_base[a["name"]] = val
                        axes[a["name"]] = val
                        labels[a["name"]] = a["labels"][j]
                    for seed in self.seeds:
                        env = dict(env_base, seed=seed)
                        pairs = []
                        sources = [(self.set, "set"), (var["set"], f"variants[{var['name']}].set")]
                        for a, j in zip(self.axes, cell):
                            sources.append((a["set"], f"grid[{a['name']}].set"))
                            sources.append((a["cases"][j], f"grid[{a['name']}].values[{j}].set"))
                        for src, where in sources:
                            for k, v in src.items():
                                pairs.append((k, substitute(v, env, f"{self.file}: {where}.{k}")))
                        overrides, seen = [], set()
                        for k, v in reversed(pairs):  # a later source wins for the same key
                            if k not in seen:
                                seen.add(k)
                                overrides.append(f"{k}={to_flow_yaml(v)}")
                        overrides.reverse()
                        args = [substitute(x, env, f"{self.file}: variants[{var['name']}].args")
                                for x in var["args"]]
                        tasks.append({"index": len(tasks), "scenario": sc["name"],
                                      "scenario_file": sc["file"], "seed": seed,
                                      "variant": var["name"], "axes": axes, "labels": labels,
                                      "cell": [sc["name"], var["name"]] + [labels[a["name"]]
                                                                           for a in self.axes],
                                      "overrides": overrides, "args": [str(a) for a in args]})
        return tasks

    def fingerprint(self):
        ident = {"format": FORMAT, "name": self.name,
                 # what the scenarios are, not where the spec finds them
                 "scenarios": [{"name": s["name"], "sha256": s["sha256"]} for s in self.scenarios],
                 "tasks": [{k: t[k] for k in ("scenario", "seed", "variant", "overrides", "args")}
                           for t in self.tasks]}
        return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()

    def sim_args(self, t):
        sc = next(s for s in self.scenarios if s["name"] == t["scenario"])
        cmd = ["--scenario", sc["path"], "--seed", str(t["seed"])]
        for o in t["overrides"]:
            cmd += ["--set", o]
        return cmd + t["args"]

    def resolved(self):
        return {"name": self.name, "description": self.description,
                "spec_file": self.path,
                "scenarios": [{k: s[k] for k in ("name", "file", "sha256")} for s in self.scenarios],
                "seeds": self.seeds, "set": self.set,
                "variants": [{k: v[k] for k in ("name", "set", "args")} for v in self.variants],
                "grid": [{k: a[k] for k in ("name", "values", "labels", "set")} for a in self.axes],
                "plots": self.plots, "threshold": self.thresholds, "slurm": self.slurm}


# ---------------------------------------------------------------- files

def write_atomic(path, text):
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def task_dir(out, i):
    return os.path.join(out, "tasks", f"{i:05d}")


def task_state(spec_fp, out, i):
    """(status record or None, summary or None); the status counts only when it is complete:
    the same campaign, a result exit code, and for 0 and 1 a readable summary."""
    d = task_dir(out, i)
    st = read_json(os.path.join(d, "status.json"))
    if not st or st.get("fingerprint") != spec_fp or st.get("exit_code") not in (0, 1, 2):
        return st, None, False
    if st["exit_code"] == 2:
        return st, None, True
    summ = read_json(os.path.join(d, "summary.json"))
    return st, summ, summ is not None


def prepare_out(spec, out, create=True):
    """Writes DIR/campaign.json, or checks that DIR holds this campaign."""
    fp = spec.fingerprint()
    path = os.path.join(out, "campaign.json")
    doc = {"format": FORMAT, "fingerprint": fp, "spec_sha256": spec.sha256,
           "spec": spec.resolved(),
           "task_count": len(spec.tasks), "tasks": spec.tasks}
    if os.path.exists(path):
        old = read_json(path)
        if not old or old.get("format") != FORMAT:
            raise SpecError(f"{out}/campaign.json: expected a softwalk-campaign record, got an "
                            "unreadable file")
        if old.get("fingerprint") != fp:
            raise SpecError(f"{out}: holds campaign '{old['spec'].get('name')}' with other tasks "
                            f"({old.get('task_count')} tasks, fingerprint {old['fingerprint'][:12]}) "
                            f"than {spec.file} ({len(spec.tasks)} tasks, {fp[:12]}): use another "
                            "--out DIR or delete this one")
        if old.get("spec") != doc["spec"] or old.get("spec_sha256") != spec.sha256:
            # the same tasks, other plots, Slurm settings or comments
            write_atomic(path, json.dumps(doc, indent=1) + "\n")
        return fp
    if not create:
        raise SpecError(f"{out}: expected a campaign directory (no campaign.json; run the campaign "
                        "first)")
    tasks = os.path.join(out, "tasks")
    if os.path.isdir(tasks) and os.listdir(tasks) and not os.path.exists(path):
        raise SpecError(f"{out}: has task results but no campaign.json: expected an empty or "
                        "new --out DIR")
    try:
        os.makedirs(os.path.join(out, "tasks"), exist_ok=True)
    except OSError as e:
        raise SpecError(f"{out}: cannot create the directory ({e.strerror})")
    write_atomic(path, json.dumps(doc, indent=1) + "\n")
    return fp


def find_sim(required=True):
    env = os.environ.get("SOFTWALK_SIM")
    if env:
        if not (os.path.isfile(env) and os.access(env, os.X_OK)):
            raise SpecError(f"SOFTWALK_SIM={env}: expected an executable softwalk-sim")
        return os.path.abspath(env)
    here = os.path.dirname(os.path.abspath(__file__))
    cand = os.path.join(here, "..", "sim", "softwalk-sim")
    if os.path.isfile(cand) and os.access(cand, os.X_OK):
        return os.path.normpath(cand)
    p = shutil.which("softwalk-sim")
    if p:
        return p
    if required:
        raise SpecError("softwalk-sim not found: expected $SOFTWALK_SIM, ../sim/softwalk-sim next "
                        "to this tool (build tree) or softwalk-sim on PATH")
    return None


def self_command():
    return [sys.executable, os.path.abspath(__file__)]


# ---------------------------------------------------------------- one task

class RecordedSpec:
    """The tasks of DIR/campaign.json, when the spec and scenario files are the bytes it was
    made from: a task then needs no YAML parsing nor expansion."""

    def __init__(self, path, out):
        self.ok = False
        self.file = path
        rec = read_json(os.path.join(out, "campaign.json"))
        try:
            with open(path, "rb") as f:
                sha = hashlib.sha256(f.read()).hexdigest()
            if not rec or rec.get("format") != FORMAT or rec.get("spec_sha256") != sha:
                return
            spec_dir = os.path.dirname(os.path.abspath(path))
            self.paths = {}
            for sc in rec["spec"]["scenarios"]:
                p = os.path.normpath(os.path.join(spec_dir, sc["file"]))
                with open(p, "rb") as f:
                    if hashlib.sha256(f.read()).hexdigest() != sc["sha256"]:
                        return
                self.paths[sc["name"]] = p
        except (OSError, KeyError, TypeError):
            return
        self.tasks = rec["tasks"]
        self.fp = rec["fingerprint"]
        self.ok = True

    def sim_args(self, t):
        cmd = ["--scenario", self.paths[t["scenario"]], "--seed", str(t["seed"])]
        for o in t["overrides"]:
            cmd += ["--set", o]
        return cmd + t["args"]


def run_task(spec, out, i, fp=None):
    if not 0 <= i < len(spec.tasks):
        raise SpecError(f"--task {i}: expected an index in [0, {len(spec.tasks) - 1}]")
    sim = find_sim()
    if fp is None:
        fp = prepare_out(spec, out)
    t = spec.tasks[i]
    d = task_dir(out, i)
    os.makedirs(d, exist_ok=True)
    _, _, done = task_state(fp, out, i)
    if done:
        return EXIT_OK
    for f in os.listdir(d):  # an unfinished earlier attempt: its record and temporary files
        if f in ("status.json", "summary.json") or ".tmp." in f:
            try:
                os.remove(os.path.join(d, f))
            except FileNotFoundError:
                pass
    tmp_summary = os.path.join(d, f"summary.json.tmp.{os.getpid()}")
    tmp_err = os.path.join(d, f"stderr.txt.tmp.{os.getpid()}")
    cmd = [sim] + spec.sim_args(t) + ["--quiet", "--summary", tmp_summary]

    def on_term(signum, frame):
        # Once: GNU parallel sends SIGTERM again while this task cleans up.
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        raise Interrupted()

    signal.signal(signal.SIGTERM, on_term)
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, on_term)
    start = time.monotonic()
    proc = None
    try:
        with open(tmp_err, "w") as err:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
            rc = proc.wait()
    except Interrupted:
        if proc and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
        for f in (tmp_summary, tmp_err):
            if os.path.exists(f):
                os.remove(f)
        return 130
    # The run is over: its record is written even if a signal comes now (a few ms).
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    wall = time.monotonic() - start
    with open(tmp_err, encoding="utf-8", errors="replace") as f:
        err_text = f.read()
    message = next((ln for ln in err_text.splitlines() if ln.strip()), "")
    summary = read_json(tmp_summary) if rc in (0, 1) else None
    if rc in (0, 1) and summary is None:
        result, message = "error", message or "softwalk-sim wrote no readable summary"
    elif rc == 0:
        result = "completed"
    elif rc == 1:
        result = "failed"
    elif rc == 2:
        result = "config_error"
    else:
        result = "error"
        message = message or (f"killed by signal {-rc}" if rc < 0 else f"exit code {rc}")
    if summary is not None:
        os.replace(tmp_summary, os.path.join(d, "summary.json"))
    elif os.path.exists(tmp_summary):
        os.remove(tmp_summary)
    if err_text:
        os.replace(tmp_err, os.path.join(d, "stderr.txt"))
    else:
        os.remove(tmp_err)
    status = {"index": i, "fingerprint": fp, "exit_code": rc, "result": result,
              "message": message, "task_wall_s": round(wall, 4), "host": os.uname().nodename,
              "finished_unix_s": round(time.time(), 3),
              "slurm_job": os.environ.get("SLURM_ARRAY_JOB_ID") or os.environ.get("SLURM_JOB_ID"),
              "command": cmd[:1] + [a for a in cmd[1:] if a != tmp_summary] + ["summary.json"]}
    # An "error" status is kept for the record; it is not a result, the task stays to do.
    write_atomic(os.path.join(d, "status.json"), json.dumps(status, indent=1) + "\n")
    if result in ("completed", "failed"):
        return EXIT_OK
    print(f"{PROG}: task {i}: {result}: {message}", file=sys.stderr)
    return EXIT_USAGE if result == "config_error" else EXIT_TASK_ERROR


# ---------------------------------------------------------------- checks before running

def preflight(spec, sim):
    """Each distinct override set once with duration_s=0: softwalk-sim checks every key and
    value as it does in a run (exit code 2 and a message naming the override)."""
    seen = set()
    for t in spec.tasks:
        key = (t["scenario"], tuple(t["overrides"]), tuple(t["args"]))
        if key in seen:
            continue
        seen.add(key)
        cmd = [sim] + spec.sim_args(t) + ["--set", "duration_s=0", "--quiet"]
        p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if p.returncode == 2:
            msg = next((ln for ln in p.stderr.splitlines() if ln.strip()), "exit code 2")
            msg = msg[len("softwalk-sim: "):] if msg.startswith("softwalk-sim: ") else msg
            raise SpecError(f"{spec.file}: task {t['index']} ({cell_text(spec, t)}): softwalk-sim "
                            f"refused it: {msg}")


def cell_text(spec, t):
    parts = [t["scenario"], f"variant {t['variant']}"] + [f"{a}={t['labels'][a]}" for a in t["labels"]]
    return ", ".join(parts)


# ---------------------------------------------------------------- the local run

def run_local(spec, out, jobs, bar):
    sim = find_sim()
    if not shutil.which("parallel"):
        raise SpecError("GNU parallel not found: expected 'parallel' on PATH (apt install parallel, "
                        "or tools/setup-deps.sh)")
    preflight(spec, sim)
    fp = prepare_out(spec, out)
    pending = [i for i in range(len(spec.tasks)) if not task_state(fp, out, i)[2]]
    n = len(spec.tasks)
    print(f"{PROG}: {spec.name}: {n} tasks, {n - len(pending)} done, running {len(pending)} "
          f"with {jobs} jobs", file=sys.stderr, flush=True)
    rc = 0
    if pending:
        listing = os.path.join(out, "pending.txt")
        write_atomic(listing, "".join(f"{i}\n" for i in pending))
        cmd = ["parallel", "--jobs", str(jobs), "--joblog", "+" + os.path.join(out, "joblog.txt"),
               "--halt", "never"]
        if bar:
            cmd.append("--bar")
        cmd += ["-q"] + self_command() + [spec.path, "--out", out, "--task", "{}",
                                          "::::", listing]
        env = dict(os.environ, SOFTWALK_SIM=sim)
        start = time.monotonic()
        proc = subprocess.Popen(cmd, env=env)
        stopping = []

        def on_signal(signum, frame):
            # Passed on to parallel (which may have it already, from the terminal or a kill of
            # the process group): on SIGINT and SIGTERM it stops the running tasks (they leave
            # no record and run again on the next start), on SIGHUP it starts no more tasks
            # and waits for the running ones to finish.
            stopping.append(signum)
            if proc.poll() is None:
                proc.send_signal(signum)

        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, on_signal)
        rc = proc.wait()
        wall = time.monotonic() - start
        now_done = sum(task_state(fp, out, i)[2] for i in pending)
        print(f"{PROG}: {now_done} of {len(pending)} tasks run in {wall:.1f} s "
              f"({now_done / wall if wall > 0 else 0:.1f} tasks/s)", file=sys.stderr, flush=True)
        if stopping:
            left = len(pending) - now_done
            print(f"{PROG}: interrupted with {left} tasks to do: rerun the same command to resume",
                  file=sys.stderr)
            return 128 + stopping[0]
    return aggregate(spec, out, fp)


# ---------------------------------------------------------------- aggregation

def wilson(k, n, z=1.959963984540054):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # Clamped to contain p: at k = 0 or k = n rounding can put a bound a hair past it.
    return (min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))


def flatten_summary(summary):
    flat = {}

    def walk(obj, prefix):
        for k, v in obj.items():
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                walk(v, key + ".")
            elif isinstance(v, list):
                if k == "pushes" and all(isinstance(p, dict) for p in v):
                    flat.setdefault(f"{prefix}push_count", len(v))
                    flat.setdefault(f"{prefix}pushes_applied", sum(bool(p.get("applied")) for p in v))
                    flat.setdefault(f"{prefix}pushes_survived", sum(bool(p.get("survived")) for p in v))
                # other lists (overrides, vectors) are in summary.json, not in the table
            else:
                if key in flat and k in ("push_count", "pushes_survived", "pushes_applied"):
                    flat[key] = v  # the simulator's own count wins over the derived one
                else:
                    flat[key] = v

    walk(summary, "")
    return flat


def csv_text(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, dict)):
        return json.dumps(v, separators=(",", ":"))
    return str(v)


def axis_columns(spec):
    """Per axis: its label column, plus axis.field for the fields of mapping values."""
    cols = []
    for a in spec.axes:
        cols.append((a["name"], a["name"], None))
        fields = []
        for v in a["values"]:
            if isinstance(v, dict):
                for k in v:
                    if k not in ("label", "name", "set") and k not in fields:
                        fields.append(k)
        for f in fields:
            cols.append((f"{a['name']}.{f}", a["name"], f))
    return cols


def collect(spec, out, fp):
    rows = []
    for t in spec.tasks:
        st, summ, done = task_state(fp, out, t["index"])
        if done:
            result = st["result"]
        elif st and st.get("fingerprint") == fp:
            result = st.get("result", "error")
        else:
            result = "missing"
        rows.append({"task": t, "status": st if st and st.get("fingerprint") == fp else None,
                     "summary": summ, "result": result,
                     "flat": flatten_summary(summ) if summ else {}})
    return rows


def median(xs):
    return statistics.median(xs) if xs else float("nan")


def numeric(row, key):
    v = row["flat"].get(key)
    return float(v) if is_number(v) and math.isfinite(v) else None


def fmt(x, digits=4):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{digits}g}"


def cell_stats(rows):
    res = [r for r in rows if r["result"] in ("completed", "failed")]
    n = len(res)
    k = sum(1 for r in res if r["summary"].get("completed") is True)
    lo, hi = wilson(k, n)
    return {"n": n, "k": k, "rate": k / n if n else float("nan"), "lo": lo, "hi": hi,
            "config_errors": sum(r["result"] == "config_error" for r in rows),
            "missing": sum(r["result"] in ("missing", "error") for r in rows),
            "com": median([x for x in (numeric(r, "com_error_rms_m") for r in res) if x is not None]),
            "tilt": median([x for x in (numeric(r, "max_tilt_deg") for r in res) if x is not None]),
            "pushes": sum(r["flat"].get("push_count", 0) or 0 for r in res),
            "pushes_survived": sum(r["flat"].get("pushes_survived", 0) or 0 for r in res)}


def dim_value(spec, row, dim):
    t = row["task"]
    if dim == "scenario":
        return t["scenario"]
    if dim == "variant":
        return t["variant"]
    return t["labels"][dim]


def dim_order(spec, dim):
    if dim == "scenario":
        return [s["name"] for s in spec.scenarios]
    if dim == "variant":
        return [v["name"] for v in spec.variants]
    return next(a["labels"] for a in spec.axes if a["name"] == dim)


def thresholds(spec, rows):
    """Per series (every dimension but the axis): the largest axis value at which the success
    rate is >= rate there and at every smaller value."""
    out = []
    for th in spec.thresholds:
        ax = next(a for a in spec.axes if a["name"] == th["axis"])
        others = [d for d in spec.dims if d != ax["name"]]
        groups = {}
        for r in rows:
            groups.setdefault(tuple(dim_value(spec, r, d) for d in others), []).append(r)
        for key, grp in groups.items():
            per = []
            for val, lab in sorted(zip(ax["values"], ax["labels"])):
                s = cell_stats([r for r in grp if r["task"]["labels"][ax["name"]] == lab])
                per.append((val, s))
            best, broken, above = None, False, []
            for val, s in per:
                if s["n"] == 0:
                    continue  # no result yet: neither passes nor breaks the run of passes
                ok = s["rate"] >= th["rate"]
                if ok and not broken:
                    best = val
                elif ok:
                    above.append(val)
                else:
                    broken = True
            out.append({"axis": ax["name"], "rate": th["rate"], "series": dict(zip(others, key)),
                        "largest": best, "also_above": above,
                        "complete": all(s["missing"] == 0 for _, s in per), "per": per})
    return out


def aggregate(spec, out, fp):
    import csv
    import io
    rows = collect(spec, out, fp)
    # results.csv
    acols = axis_columns(spec)
    skeys = []
    for r in rows:
        for k in r["flat"]:
            if k not in skeys:
                skeys.append(k)
    fixed = ["index", "scenario", "seed", "variant"] + [c for c, _, _ in acols] + [
        "result", "exit_code", "task_wall_s"]
    sum_cols = [(k, k if k not in fixed else f"summary.{k}") for k in skeys]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(fixed + [c for _, c in sum_cols])
    for r in rows:
        t = r["task"]
        line = [t["index"], t["scenario"], t["seed"], t["variant"]]
        for _, axis, field in acols:
            v = t["axes"][axis]
            line.append(t["labels"][axis] if field is None else
                        (v.get(field) if isinstance(v, dict) else None))
        st = r["status"] or {}
        line += [r["result"], st.get("exit_code"), st.get("task_wall_s")]
        line += [r["flat"].get(k) for k, _ in sum_cols]
        w.writerow([csv_text(x) for x in line])
    write_atomic(os.path.join(out, "results.csv"), buf.getvalue())

    # results.md
    counts = {}
    for r in rows:
        counts[r["result"]] = counts.get(r["result"], 0) + 1
    cells = {}
    for r in rows:
        cells.setdefault(tuple(r["task"]["cell"]), []).append(r)
    any_push = any("push_count" in r["flat"] for r in rows)
    md = [f"# Campaign {spec.name}", ""]
    if spec.description:
        md += [spec.description.strip(), ""]
    md += [f"{len(rows)} tasks ({', '.join(f'{v} {k}' for k, v in sorted(counts.items()))}); "
           f"spec `{spec.path}`, fingerprint `{fp[:12]}`. Success: the summary's `completed` is "
           "true; the interval is the 95 % Wilson score interval; medians over the tasks with a "
           "result.", ""]
    head = ["scenario", "variant"] + [a["name"] for a in spec.axes] + [
        "n", "successes", "success rate", "95 % CI", "median com_error_rms_m [m]",
        "median max_tilt_deg [deg]"]
    if any_push:
        head.append("pushes survived")
    head.append("not done")
    md += ["## Cells", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, grp in cells.items():
        s = cell_stats(grp)
        line = list(key) + [str(s["n"]), str(s["k"]), fmt(s["rate"], 3),
                            f"[{fmt(s['lo'], 3)}, {fmt(s['hi'], 3)}]", fmt(s["com"]), fmt(s["tilt"])]
        if any_push:
            line.append(f"{s['pushes_survived']}/{s['pushes']}")
        nd = []
        if s["missing"]:
            nd.append(f"{s['missing']} missing")
        if s["config_errors"]:
            nd.append(f"{s['config_errors']} config errors")
        line.append(", ".join(nd) or "0")
        md.append("| " + " | ".join(line) + " |")
    ths = thresholds(spec, rows)
    if ths:
        md += ["", "## Thresholds", ""]
        for th in ths:
            series = ", ".join(f"{k}={v}" for k, v in th["series"].items())
            largest = "none" if th["largest"] is None else label_of(th["largest"])
            per = ", ".join(f"{label_of(v)}: {s['k']}/{s['n']}" for v, s in th["per"])
            extra = (f"; non-monotone: also >= {th['rate']:g} at "
                     + ", ".join(label_of(v) for v in th["also_above"])) if th["also_above"] else ""
            inc = "" if th["complete"] else " (incomplete: tasks missing)"
            md.append(f"- {series}: largest `{th['axis']}` survived at >= {th['rate'] * 100:g} %: "
                      f"**{largest}**{extra}{inc} ({per})")
    errs = [r for r in rows if r["result"] in ("config_error", "error")]
    if errs:
        md += ["", "## Tasks with errors", ""]
        for r in errs[:50]:
            md.append(f"- task {r['task']['index']} ({cell_text(spec, r['task'])}, seed "
                      f"{r['task']['seed']}): {r['result']}: {r['status'].get('message', '')}")
        if len(errs) > 50:
            md.append(f"- ... and {len(errs) - 50} more (results.csv)")
    pngs = plots(spec, rows, out) if spec.plots else []
    if pngs:
        md += ["", "## Plots", ""] + [f"![{os.path.basename(p)}](plots/{os.path.basename(p)})"
                                      for p in pngs]
    write_atomic(os.path.join(out, "results.md"), "\n".join(md) + "\n")

    missing = counts.get("missing", 0) + counts.get("error", 0)
    print(f"{PROG}: {spec.name}: {len(rows)} tasks: "
          + ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
          + f"; {os.path.join(out, 'results.md')}", file=sys.stderr)
    for th in ths:
        series = ", ".join(f"{k}={v}" for k, v in th["series"].items())
        largest = "none" if th["largest"] is None else label_of(th["largest"])
        print(f"{PROG}:   {series}: largest {th['axis']} survived at >= {th['rate'] * 100:g} %: "
              f"{largest}", file=sys.stderr)
    if counts.get("config_error"):
        first = next(r for r in rows if r["result"] == "config_error")
        print(f"{PROG}: {counts['config_error']} tasks refused by softwalk-sim, e.g. task "
              f"{first['task']['index']}: {first['status'].get('message', '')}", file=sys.stderr)
        return EXIT_USAGE
    if missing:
        print(f"{PROG}: {missing} tasks not done: run the campaign again (the same command, or "
              "the Slurm array) to run them", file=sys.stderr)
        return EXIT_INCOMPLETE
    return EXIT_OK


def plots(spec, rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(os.path.join(out, "plots"), exist_ok=True)
    files = []
    for p in spec.plots:
        facets = dim_order(spec, p["facet"]) if p["facet"] else [None]
        series = dim_order(spec, p["series"]) if p["series"] else [None]
        xs = dim_order(spec, p["x"])
        ax_def = next((a for a in spec.axes if a["name"] == p["x"]), None)
        numeric_x = ax_def is not None and ax_def["numeric"]
        xpos = ([float(v) for v in ax_def["values"]] if numeric_x else list(range(len(xs))))
        ncol = min(3, len(facets))
        nrow = math.ceil(len(facets) / ncol)
        fig, axs = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 3.8 * nrow), squeeze=False,
                                sharey=True)
        stat, key = p["y"]["stat"], p["y"]["key"]
        for fi, fv in enumerate(facets):
            ax = axs[fi // ncol][fi % ncol]
            for si, sv in enumerate(series):
                ys, lo, hi, ns = [], [], [], []
                for xv in xs:
                    sel = [r for r in rows if dim_value(spec, r, p["x"]) == xv
                           and (fv is None or dim_value(spec, r, p["facet"]) == fv)
                           and (sv is None or dim_value(spec, r, p["series"]) == sv)]
                    res = [r for r in sel if r["result"] in ("completed", "failed")]
                    if stat == "success_rate":
                        s = cell_stats(sel)
                        ys.append(s["rate"])
                        lo.append(s["rate"] - s["lo"] if s["n"] else float("nan"))
                        hi.append(s["hi"] - s["rate"] if s["n"] else float("nan"))
                        ns.append(f"{s['k']}/{s['n']}")
                    else:
                        vals = [x for x in (numeric(r, key) for r in res) if x is not None]
                        if not vals:
                            ys.append(float("nan"))
                        else:
                            ys.append(statistics.fmean(vals) if stat == "mean" else median(vals))
                        ns.append(f"n={len(vals)}")
                # Series side by side, a little apart, so that equal values stay visible.
                span = (max(xpos) - min(xpos)) or 1.0
                off = (si - (len(series) - 1) / 2) * (0.06 if not numeric_x else 0.012 * span)
                xp = [x + off for x in xpos]
                lab = str(sv) if sv is not None else None
                if stat == "success_rate":
                    line = ax.errorbar(xp, ys, yerr=[lo, hi], marker="o", capsize=3, label=lab)
                    colour = line[0].get_color()
                    for x, y, t in zip(xp, ys, ns):
                        if not math.isnan(y):
                            ax.annotate(t, (x, y), textcoords="offset points", xytext=(0, 6),
                                        ha="center", fontsize=7, color=colour)
                else:
                    ax.plot(xp, ys, marker="o", label=lab)
            if not numeric_x:
                ax.set_xticks(xpos)
                ax.set_xticklabels(xs, rotation=20)
            ax.set_xlabel(p["x"])
            if fi % ncol == 0:
                ax.set_ylabel("success rate (95 % Wilson)" if stat == "success_rate"
                              else f"{stat} of {key}")
            if stat == "success_rate":
                ax.set_ylim(-0.05, 1.12)
            if fv is not None:
                ax.set_title(f"{p['facet']} = {fv}", fontsize=10)
            ax.grid(True, alpha=0.3)
            if p["series"] and fi == 0:
                ax.legend(title=p["series"], fontsize=8)
        for fi in range(len(facets), nrow * ncol):
            axs[fi // ncol][fi % ncol].set_visible(False)
        fig.suptitle(p["title"] or f"{spec.name}: {p['name']}")
        fig.tight_layout()
        path = os.path.join(out, "plots", f"{p['name']}.png")
        tmp = path + f".tmp.{os.getpid()}.png"
        fig.savefig(tmp, dpi=110)
        plt.close(fig)
        os.replace(tmp, path)
        files.append(path)
    return files


# ---------------------------------------------------------------- Slurm

def write_slurm(spec, out):
    sim = find_sim(required=False)
    fp = prepare_out(spec, out)
    n = len(spec.tasks)
    s = spec.slurm
    out_abs = os.path.abspath(out)
    logs = os.path.join(out_abs, "slurm")
    os.makedirs(logs, exist_ok=True)
    tool = os.path.join(os.path.dirname(os.path.abspath(__file__)), "softwalk-campaign")
    q = lambda x: "'" + x.replace("'", "'\\''") + "'"  # noqa: E731
    lines = ["#!/bin/bash",
             f"# Campaign {spec.name}: {n} softwalk-sim tasks as a Slurm job array.",
             f"#   sbatch {q(os.path.join(out_abs, 'slurm.sh'))}",
             "# Each array task runs one campaign task; a task already done is skipped, so the",
             "# array (or some of its ids) may be resubmitted. Afterwards, on any node:",
             f"#   {q(tool)} {q(spec.path)} --out {q(out_abs)} --aggregate-only",
             "# or as a dependent job:",
             f"#   sbatch --dependency=afterany:JOBID --wrap \"{tool} {spec.path} --out {out_abs} "
             "--aggregate-only\"",
             f"# By hand (no Slurm): SLURM_ARRAY_TASK_ID=7 bash {os.path.join(out_abs, 'slurm.sh')}",
             f"#SBATCH --job-name=softwalk-{spec.name}",
             f"#SBATCH --array=0-{n - 1}%{min(s['throttle'], n)}",
             f"#SBATCH --time={s['time']}",
             f"#SBATCH --mem={s['mem']}",
             f"#SBATCH --cpus-per-task={s['cpus_per_task']}",
             "#SBATCH --ntasks=1",
             f"#SBATCH --output={logs}/%A_%a.out",
             f"#SBATCH --error={logs}/%A_%a.err"]
    for k in ("partition", "account"):
        if k in s:
            lines.append(f"#SBATCH --{k}={s[k]}")
    lines += [f"#SBATCH {x}" for x in s.get("extra", [])]
    lines += ["set -euo pipefail",
              ": \"${SLURM_ARRAY_TASK_ID:?set by Slurm (sbatch --array), or by hand for one task}\""]
    if sim:
        lines.append(f"export SOFTWALK_SIM=\"${{SOFTWALK_SIM:-{sim}}}\"")
    lines.append(f"exec {q(tool)} {q(spec.path)} --out {q(out_abs)} --task \"$SLURM_ARRAY_TASK_ID\"")
    path = os.path.join(out, "slurm.sh")
    write_atomic(path, "\n".join(lines) + "\n")
    os.chmod(path, 0o755)
    print(f"{PROG}: {spec.name}: {n} tasks (fingerprint {fp[:12]}); submit with: sbatch {path}",
          file=sys.stderr)
    return EXIT_OK


# ---------------------------------------------------------------- the command line

HELP_EPILOG = """\
outputs in DIR:
  campaign.json          the resolved spec and the expanded task list (with a fingerprint)
  tasks/NNNNN/           summary.json, status.json (exit code, result), stderr.txt of task N
  joblog.txt             GNU parallel's job log (appended on every run)
  pending.txt            the task indices the last local run gave to GNU parallel
  results.csv            one row per task: its dimensions, result and the summary's keys
  results.md             per cell: n, successes, success rate with a 95 % Wilson interval,
                         medians of com_error_rms_m and max_tilt_deg; thresholds
  plots/NAME.png         the plots the spec declares
  slurm.sh               with --slurm: the sbatch job-array script

A campaign interrupted (Ctrl-C, SIGTERM: running tasks are stopped; SIGHUP: they finish
first) resumes with the same command: only tasks without a complete result are run
again. softwalk-sim is $SOFTWALK_SIM, else ../sim/softwalk-sim next to this tool (the
build tree), else softwalk-sim on PATH.
The spec format: config/campaigns/README.md. Running campaigns: docs/campaigns.md.

exit codes: 0 done, 1 tasks not done (rerun to resume), 2 usage or configuration error."""


def main(argv):
    import argparse

    class Parser(argparse.ArgumentParser):
        def error(self, message):
            print(f"{PROG}: {message} (see --help)", file=sys.stderr)
            sys.exit(EXIT_USAGE)

    ap = Parser(prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
                description="Runs a campaign of softwalk-sim episodes (scenarios x seeds x "
                "variants x a grid of --set overrides) with GNU parallel or a Slurm job array, "
                "and aggregates the results.", epilog=HELP_EPILOG)
    ap.add_argument("spec", metavar="SPEC.yaml", help="campaign spec (config/campaigns/*.yaml)")
    ap.add_argument("--out", metavar="DIR", help="campaign directory (created; reused to resume)")
    ap.add_argument("--jobs", metavar="N", type=int, default=os.cpu_count() or 1,
                    help="tasks at once with GNU parallel (default: the number of cores, %(default)s)")
    ap.add_argument("--slurm", action="store_true",
                    help="write DIR/slurm.sh (an sbatch job array of the tasks) instead of running")
    ap.add_argument("--task", metavar="I", type=int,
                    help="run task I alone (what GNU parallel and the Slurm array call)")
    ap.add_argument("--aggregate-only", action="store_true",
                    help="only aggregate the results in DIR (after a Slurm array)")
    ap.add_argument("--list", action="store_true",
                    help="print the expanded tasks (index, dimensions, softwalk-sim arguments)")
    ap.add_argument("--no-bar", action="store_true", help="no progress bar (parallel --bar, shown when stderr is a terminal)")
    a = ap.parse_args(argv)
    modes = sum([a.slurm, a.task is not None, a.aggregate_only, a.list])
    if modes > 1:
        raise SpecError("--slurm, --task, --aggregate-only and --list: expected one of them at most")
    if a.jobs < 1:
        raise SpecError(f"--jobs: expected an integer >= 1, got {a.jobs}")
    if a.task is not None and a.out:
        rec = RecordedSpec(a.spec, a.out)
        if rec.ok:
            return run_task(rec, a.out, a.task, rec.fp)
    spec = Spec(a.spec).load()
    if a.list:
        for t in spec.tasks:
            print(f"{t['index']}\t{cell_text(spec, t)}, seed {t['seed']}\tsoftwalk-sim "
                  + " ".join(shlex_quote(x) for x in spec.sim_args(t)))
        return EXIT_OK
    if not a.out:
        raise SpecError("--out: expected a campaign directory (--out DIR)")
    if a.task is not None:
        return run_task(spec, a.out, a.task)
    if a.slurm:
        sim = find_sim(required=False)
        if sim:
            preflight(spec, sim)
        return write_slurm(spec, a.out)
    if a.aggregate_only:
        fp = prepare_out(spec, a.out, create=False)
        return aggregate(spec, a.out, fp)
    bar = not a.no_bar and sys.stderr.isatty()
    return run_local(spec, a.out, a.jobs, bar)


def shlex_quote(s):
    import shlex
    return shlex.quote(s)


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except SpecError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        sys.exit(EXIT_USAGE)
    except KeyboardInterrupt:
        sys.exit(130)
    except BrokenPipeError:
        sys.exit(0)
