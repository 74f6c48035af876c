"""The sweep file (scenes/sweeps/*.yaml): loading, validation, and the sample design.

Every error names the file, the key path and the line (SpecError; the driver exits 2).
See hil/sweep/README.md for the schema.
"""
import copy
import hashlib
import json
import math
import os
import re

import numpy as np
import yaml


class SpecError(Exception):
    def __init__(self, file, key, line, what):
        where = file
        if line:
            where += f":{line}"
        if key:
            where += f": {key}"
        super().__init__(f"{where}: {what}")


# --- YAML with line numbers ---------------------------------------------------------------------

class _LDict(dict):
    """A mapping that remembers the line of each key (1-based) and its own."""
    line = 0
    key_lines = None


class _LList(list):
    line = 0


class _Loader(yaml.SafeLoader):
    pass


def _map(loader, node):
    loader.flatten_mapping(node)
    d = _LDict()
    d.line = node.start_mark.line + 1
    d.key_lines = {}
    for k_node, v_node in node.value:
        k = loader.construct_object(k_node, deep=True)
        if k in d:
            raise SpecError(loader.name, str(k), k_node.start_mark.line + 1, "duplicate key")
        d[k] = loader.construct_object(v_node, deep=True)
        d.key_lines[k] = k_node.start_mark.line + 1
    return d


def _seq(loader, node):
    l = _LList(loader.construct_object(v, deep=True) for v in node.value)
    l.line = node.start_mark.line + 1
    return l


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _map)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _seq)


def load_yaml_lines(path):
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        raise SpecError(path, "", 0, f"cannot open: {e.strerror}")
    try:
        loader = _Loader(text)
        loader.name = path
        try:
            return loader.get_single_data(), text
        finally:
            loader.dispose()
    except yaml.MarkedYAMLError as e:
        line = e.problem_mark.line + 1 if e.problem_mark else 0
        raise SpecError(path, "", line, f"malformed YAML: {e.problem}")


class _Node:
    """A value of the sweep file with its key path and line, for messages."""

    def __init__(self, file, value, path, line):
        self.file, self.v, self.path, self.line = file, value, path, line

    def fail(self, what):
        raise SpecError(self.file, self.path, self.line, what)

    def has(self, k):
        return isinstance(self.v, dict) and k in self.v

    def __getitem__(self, k):
        if not isinstance(self.v, dict):
            self.fail("expected a mapping")
        if k not in self.v:
            self.fail(f"missing key '{k}'")
        line = self.v.key_lines.get(k, self.line) if getattr(self.v, "key_lines", None) else self.line
        return _Node(self.file, self.v[k], f"{self.path}.{k}" if self.path else k, line)

    def get(self, k, default):
        return self[k] if self.has(k) else _Node(self.file, default, k, self.line)

    def items(self):
        return [(i, _Node(self.file, x, f"{self.path}[{i}]", getattr(x, "line", self.line)))
                for i, x in enumerate(self.seq())]

    def only(self, keys):
        if not isinstance(self.v, dict):
            self.fail("expected a mapping")
        for k in self.v:
            if k not in keys:
                self[k].fail(f"unknown key (expected one of: {', '.join(keys)})")

    def seq(self):
        if not isinstance(self.v, list):
            self.fail("expected a list")
        return self.v

    def num(self):
        if isinstance(self.v, bool) or not isinstance(self.v, (int, float)) or not math.isfinite(self.v):
            self.fail("expected a finite number")
        return float(self.v)

    def pos(self):
        v = self.num()
        if not v > 0:
            self.fail("must be > 0")
        return v

    def int_(self, lo, hi):
        v = self.v
        if isinstance(v, bool) or not isinstance(v, int) or v < lo or v > hi:
            self.fail(f"expected a whole number {lo}..{hi}")
        return v

    def str_(self):
        if not isinstance(self.v, str) or not self.v:
            self.fail("expected a string")
        return self.v

    def boolean(self):
        if not isinstance(self.v, bool):
            self.fail("expected true or false")
        return self.v


# --- paths into the robot file and the scenario ------------------------------------------------

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\*|\d+)\]|\.")


def parse_path(text):
    """'legs[*].actuated_joints[0].friction.coulomb_Nm' -> ['legs', '*', 'actuated_joints', 0, ...]."""
    out, pos = [], 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise ValueError(f"bad path syntax at '{text[pos:]}'")
        if m.group(1):
            out.append(m.group(1))
        elif m.group(2):
            out.append("*" if m.group(2) == "*" else int(m.group(2)))
        pos = m.end()
    if not out:
        raise ValueError("empty path")
    return out


def expand(doc, toks, create=False):
    """Concrete leaf paths (lists of keys / indices) that `toks` matches in `doc`. With `create`,
    missing mapping keys on the way (and at the leaf) are accepted (created by set_leaf)."""
    res = []

    def rec(node, i, acc):
        if i == len(toks):
            res.append(acc)
            return
        t = toks[i]
        if t == "*":
            if not isinstance(node, list):
                raise KeyError(f"'{_fmt(acc)}' is not a list")
            for j in range(len(node)):
                rec(node[j], i + 1, acc + [j])
        elif isinstance(t, int):
            if not isinstance(node, list) or t >= len(node):
                raise KeyError(f"'{_fmt(acc + [t])}' does not exist")
            rec(node[t], i + 1, acc + [t])
        else:
            if not isinstance(node, dict):
                raise KeyError(f"'{_fmt(acc)}' is not a mapping")
            if t not in node:
                if not create or any(x == "*" or isinstance(x, int) for x in toks[i + 1:]):
                    raise KeyError(f"'{_fmt(acc + [t])}' does not exist")
                res.append(acc + list(toks[i:]))
                return
            rec(node[t], i + 1, acc + [t])

    rec(doc, 0, [])
    return res


def _fmt(p):
    s = ""
    for t in p:
        s += f"[{t}]" if isinstance(t, int) else (("." if s else "") + t)
    return s


fmt_path = _fmt


def get_leaf(doc, p):
    for t in p:
        doc = doc[t]
    return doc


def has_leaf(doc, p):
    try:
        get_leaf(doc, p)
        return True
    except (KeyError, IndexError, TypeError):
        return False


def set_leaf(doc, p, value):
    for t in p[:-1]:
        if isinstance(t, str) and t not in doc:
            doc[t] = {}
        doc = doc[t]
    doc[p[-1]] = value


# --- the spec ---------------------------------------------------------------------------------

DISTS = ("normal", "uniform", "lognormal")
SECTIONS = {"plant": "robot", "bench": "scenario", "disturbances": "scenario"}
TOP_KEYS = ["name", "description", "scenario", "robot", "samples", "seed", "sampling", "controller",
            "fixed", "plant", "bench", "disturbances", "metrics", "thresholds", "timeout_s"]
PARAM_KEYS = ["name", "path", "paths", "target", "dist", "mean", "sigma", "low", "high", "median",
              "mode", "nominal", "per_element", "round", "min", "max"]


class Param:
    """One sampled quantity: a column of the design, applied to one or more leaves."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def value(self, nominal, u):
        """The leaf's value for the unit-interval draw u (0 < u < 1)."""
        from scipy import stats
        if self.dist == "normal":
            x = float(stats.norm.ppf(u, loc=self.mean, scale=self.sigma))
        elif self.dist == "uniform":
            x = self.low + (self.high - self.low) * u
        else:  # lognormal: a positive factor (relative) or value (absolute) with the given median
            x = self.median * math.exp(self.sigma * float(stats.norm.ppf(u)))
        if self.dist == "lognormal":
            v = nominal * x if self.mode == "relative" else x
        else:
            v = nominal * (1 + x) if self.mode == "relative" else nominal + x
        if self.lo is not None:
            v = max(self.lo, v)
        if self.hi is not None:
            v = min(self.hi, v)
        if self.round:
            return int(round(v))
        return float(v)

    def error(self, nominal, value):
        """The sampled error as the analysis reports it: relative (value / nominal - 1) or absolute
        (value - nominal)."""
        if self.mode == "relative":
            return value / nominal - 1 if nominal else float("nan")
        return value - nominal


class Spec:
    pass


def _resolve_file(node, base_dir, root):
    p = node.str_()
    cands = [p] if os.path.isabs(p) else [os.path.join(base_dir, p), os.path.join(root, p)]
    for c in cands:
        if os.path.isfile(c):
            return os.path.normpath(os.path.abspath(c))
    node.fail(f"file not found: {p}")


def load_spec(path, root, known_metrics=None):
    """Loads and validates a sweep file; returns a Spec. @raises SpecError."""
    data, text = load_yaml_lines(path)
    top = _Node(path, data, "", getattr(data, "line", 1))
    if not isinstance(data, dict):
        top.fail("expected a mapping at the top level")
    top.only(TOP_KEYS)
    s = Spec()
    s.file = os.path.abspath(path)
    s.text = text
    s.root = root
    base_dir = os.path.dirname(s.file)
    s.name = top["name"].str_()
    s.description = top["description"].str_() if top.has("description") else ""
    s.scenario_file = _resolve_file(top["scenario"], base_dir, root)
    with open(s.scenario_file) as f:
        s.scenario = yaml.safe_load(f)
    if not isinstance(s.scenario, dict) or "phases" not in s.scenario:
        top["scenario"].fail(f"not a scenario file (no phases): {s.scenario_file}")
    sdir = os.path.dirname(s.scenario_file)
    # The plant's base robot file: the sweep's `robot`, else the scenario's plant / robot file.
    if top.has("robot"):
        s.robot_file = _resolve_file(top["robot"], base_dir, root)
    else:
        rel = (s.scenario.get("plant") or {}).get("robot_file") or s.scenario.get("robot")
        s.robot_file = (os.path.normpath(os.path.join(sdir, rel)) if rel
                        else os.path.join(root, "scenes/robot/rapr9.yaml"))
    with open(s.robot_file) as f:
        s.robot = yaml.safe_load(f)
    # Paths in the scenario are relative to its folder: make them relative to the repository root
    # so a worker on another host (same checkout, another place) resolves them against its own.
    s.scenario = _rebase_scenario(s.scenario, sdir, root)
    s.samples = top["samples"].int_(1, 1000000)
    s.seed = top["seed"].int_(0, 2**63 - 1) if top.has("seed") else 1
    s.sampling = top["sampling"].str_() if top.has("sampling") else "random"
    if s.sampling not in ("random", "lhs"):
        top["sampling"].fail("expected random or lhs")
    s.controller = top["controller"].str_() if top.has("controller") else "nominal"
    if s.controller not in ("nominal", "plant"):
        top["controller"].fail("expected nominal (the controller keeps the scenario's model) or plant")
    s.timeout_s = top["timeout_s"].pos() if top.has("timeout_s") else 900.0
    # Fixed changes, before sampling: {robot: {PATH: VALUE}, scenario: {PATH: VALUE}}.
    s.fixed = []
    if top.has("fixed"):
        fx = top["fixed"]
        fx.only(["robot", "scenario"])
        for target in ("robot", "scenario"):
            if not fx.has(target):
                continue
            m = fx[target]
            if not isinstance(m.v, dict):
                m.fail("expected a mapping PATH: VALUE")
            doc = s.robot if target == "robot" else s.scenario
            for k in m.v:
                n = m[k]
                try:
                    leaves = expand(doc, parse_path(str(k)), create=True)
                except (ValueError, KeyError) as e:
                    n.fail(f"bad path: {e}")
                for leaf in leaves:
                    set_leaf(doc, leaf, copy.deepcopy(_plain(n.v)))
                s.fixed.append((target, str(k), _plain(n.v)))
    # The sampled parameters.
    s.params = []
    names = set()
    for sec, default_target in SECTIONS.items():
        if not top.has(sec):
            continue
        for i, pn in top[sec].items():
            p = _param(pn, default_target, s)
            for col in p.columns:
                if col in names:
                    pn["name"].fail(f"duplicate parameter name '{col}'") if pn.has("name") else pn.fail(
                        f"duplicate parameter name '{col}'")
                names.add(col)
            p.section = sec
            s.params.append(p)
    if not s.params:
        top.fail("no parameters: give at least one entry under plant, bench or disturbances")
    s.metrics = None
    if top.has("metrics"):
        s.metrics = []
        for i, m in top["metrics"].items():
            name = m.str_()
            if known_metrics is not None and name not in known_metrics:
                m.fail(f"unknown metric '{name}' (rapr run --list-metrics)")
            s.metrics.append(name)
    s.thresholds = {}
    if top.has("thresholds"):
        th = top["thresholds"]
        if not isinstance(th.v, dict):
            th.fail("expected a mapping METRIC: LIMIT")
        for k in th.v:
            if known_metrics is not None and k not in known_metrics:
                th[k].fail(f"unknown metric '{k}' (rapr run --list-metrics)")
            s.thresholds[k] = th[k].num()
    for a in (s.scenario.get("assertions") or {}):
        if known_metrics is not None and a not in known_metrics:
            top["scenario"].fail(f"the scenario asserts an unknown metric '{a}'")
    s.hash = hashlib.sha256(json.dumps(
        {"text": text, "scenario": s.scenario, "robot": s.robot}, sort_keys=True, default=str
    ).encode()).hexdigest()[:16]
    return s


def _plain(v):
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_plain(x) for x in v]
    return v


def _rebase_scenario(sc, sdir, root):
    sc = copy.deepcopy(sc)

    def rebase(d, k):
        if isinstance(d, dict) and isinstance(d.get(k), str) and not os.path.isabs(d[k]):
            d[k] = os.path.relpath(os.path.normpath(os.path.join(sdir, d[k])), root)

    rebase(sc, "robot")
    rebase(sc, "scene")
    rebase(sc.get("plant"), "robot_file")
    rebase(sc.get("controller"), "robot_file")
    return sc


def _param(pn, default_target, s):
    pn.only(PARAM_KEYS)
    target = pn["target"].str_() if pn.has("target") else default_target
    if target not in ("robot", "scenario"):
        pn["target"].fail("expected robot or scenario")
    if pn.has("path") == pn.has("paths"):
        pn.fail("give exactly one of path or paths")
    path_nodes = [pn["path"]] if pn.has("path") else [n for _, n in pn["paths"].items()]
    dist = pn["dist"].str_()
    if dist not in DISTS:
        pn["dist"].fail(f"expected one of {', '.join(DISTS)}")
    mode = pn["mode"].str_() if pn.has("mode") else "relative"
    if mode not in ("relative", "absolute"):
        pn["mode"].fail("expected relative or absolute")
    p = Param(dist=dist, mode=mode, target=target, mean=0.0, sigma=None, low=None, high=None,
              median=1.0, lo=None, hi=None, round=False)
    if dist in ("normal", "lognormal"):
        p.sigma = pn["sigma"].pos()
        for k in ("low", "high"):
            if pn.has(k):
                pn[k].fail(f"'{k}' is for uniform; {dist} takes sigma")
    if dist == "normal" and pn.has("mean"):
        p.mean = pn["mean"].num()
    if dist == "lognormal" and pn.has("median"):
        p.median = pn["median"].pos()
    if dist == "uniform":
        p.low, p.high = pn["low"].num(), pn["high"].num()
        if not p.high > p.low:
            pn["high"].fail("must be > low")
        if pn.has("sigma"):
            pn["sigma"].fail("'sigma' is for normal and lognormal; uniform takes low and high")
    if pn.has("min"):
        p.lo = pn["min"].num()
    if pn.has("max"):
        p.hi = pn["max"].num()
    if pn.has("round"):
        p.round = pn["round"].boolean()
    p.nominal = pn["nominal"].num() if pn.has("nominal") else None
    per_element = pn["per_element"].boolean() if pn.has("per_element") else False
    doc = s.robot if target == "robot" else s.scenario
    leaves = []
    for n in path_nodes:
        try:
            toks = parse_path(n.str_())
            found = expand(doc, toks, create=p.nominal is not None)
        except ValueError as e:
            n.fail(f"bad path: {e}")
        except KeyError as e:
            n.fail(f"not in the {'robot file ' + s.robot_file if target == 'robot' else 'scenario'}: "
                   f"{e.args[0]} (give 'nominal' to create it)")
        if not found:
            n.fail("matches nothing")
        for leaf in found:
            if has_leaf(doc, leaf):
                v = get_leaf(doc, leaf)
                if not _numeric(v):
                    n.fail(f"'{_fmt(leaf)}' is not a number or a list of numbers")
            elif p.nominal is None:
                n.fail(f"'{_fmt(leaf)}' does not exist (give 'nominal')")
            leaves.append(leaf)
    if p.mode == "relative" and p.dist != "lognormal" and p.lo is None:
        p.lo = None  # no clamp unless asked
    p.leaves = leaves
    base = pn["name"].str_() if pn.has("name") else path_nodes[0].v
    p.name = base
    p.per_element = per_element
    p.columns = [f"{base}.{k}" for k in range(len(leaves))] if per_element else [base]
    p.key = pn.path
    return p


def _numeric(v):
    if isinstance(v, bool):
        return False
    if isinstance(v, (int, float)):
        return True
    if isinstance(v, list):
        return all(_numeric(x) for x in v)
    return False


# --- the design -------------------------------------------------------------------------------

def unit_design(n, d, seed, sampling):
    """n x d points in (0, 1): independent uniforms or a Latin hypercube (one point per stratum of
    every column, strata permuted independently), from numpy's PCG64 seeded with `seed`."""
    rng = np.random.Generator(np.random.PCG64(seed))
    if sampling == "lhs":
        u = np.empty((n, d))
        for j in range(d):
            u[:, j] = (rng.permutation(n) + rng.random(n)) / n
    else:
        u = rng.random((n, d))
    return np.clip(u, 1e-12, 1 - 1e-12)


def _apply(p, nominal, u):
    if isinstance(nominal, list):
        return [_apply(p, x, u) for x in nominal]
    return p.value(nominal, u)


def _first_number(v):
    while isinstance(v, list):
        v = v[0]
    return v


def nominal_sample(spec):
    """The nominal run (id -1): the base robot file and scenario with the fixed changes and every
    parameter at its nominal value (leaves the sweep creates get their `nominal`)."""
    robot = copy.deepcopy(spec.robot)
    scen = copy.deepcopy(spec.scenario)
    errs, values = {}, {}
    for p in spec.params:
        doc = robot if p.target == "robot" else scen
        for li, leaf in enumerate(p.leaves):
            if not has_leaf(doc, leaf):
                set_leaf(doc, leaf, int(p.nominal) if p.round else p.nominal)
            name = p.columns[li] if p.per_element else p.columns[0]
            errs.setdefault(name, 0.0)
            values.setdefault(name, _first_number(get_leaf(doc, leaf)))
    return {"id": -1, "errors": errs, "values": values, "robot": robot, "scenario": scen}


def build_samples(spec):
    """The samples: per sample its id, the parameters' errors (the design columns) and the
    generated robot file and scenario (plain Python data)."""
    ncols = sum(len(p.columns) for p in spec.params)
    u = unit_design(spec.samples, ncols, spec.seed, spec.sampling)
    out = []
    for i in range(spec.samples):
        robot = copy.deepcopy(spec.robot)
        scen = copy.deepcopy(spec.scenario)
        errs, values = {}, {}
        j = 0
        for p in spec.params:
            doc = robot if p.target == "robot" else scen
            for li, leaf in enumerate(p.leaves):
                col = j + li if p.per_element else j
                nominal = get_leaf(doc, leaf) if has_leaf(doc, leaf) else p.nominal
                v = _apply(p, nominal, float(u[i, col]))
                set_leaf(doc, leaf, v)
                name = p.columns[li] if p.per_element else p.columns[0]
                if name not in errs:
                    n0, v0 = _first_number(nominal), _first_number(v)
                    errs[name] = p.error(n0, v0)
                    values[name] = v0
            j += len(p.columns)
        out.append({"id": i, "errors": errs, "values": values, "robot": robot, "scenario": scen})
    return out
