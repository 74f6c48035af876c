#!/usr/bin/python3
"""Tests of rapr sweep (ctest label `sweep`): `test_sweep.py CASE RAPR_BIN WORK_DIR`.

Cases: design (the sample design: deterministic for a seed, LHS strata, distributions), src (the
standardised regression coefficients on synthetic data), tiny (8 samples on a 2-worker
LocalCluster, twice: the same metrics), kill (a worker SIGKILLed mid-sweep: its tasks rerun,
nothing lost or duplicated, the same metrics), resume (a rerun skips finished samples and drops a
line cut by a killed driver), bad (bad sweep files: exit 2, file:line: key in the message).
"""
import json
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "hil", "sweep"))
SCRIPT = os.path.join(ROOT, "scripts", "rapr-sweep")
TINY = os.path.join(HERE, "tiny.yaml")

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def sweep(rapr, *args, expect=0):
    p = subprocess.run(["/usr/bin/python3", SCRIPT, *args, "--rapr", rapr, "--quiet"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
    out = p.stdout.decode() + p.stderr.decode()
    if p.returncode != expect:
        print(out)
    check(p.returncode == expect, f"rapr-sweep {' '.join(args)} exits {expect} (got {p.returncode})")
    return out


def rows(out_dir, nominal=False):
    with open(os.path.join(out_dir, "results.jsonl")) as f:
        r = [json.loads(l) for l in f if l.strip()]
    return r if nominal else [x for x in r if x["id"] >= 0]


def fresh(d):
    shutil.rmtree(d, ignore_errors=True)
    return d


def case_design(rapr, work):
    from rapr_sweep import spec as S
    import numpy as np
    sp = S.load_spec(TINY, ROOT)
    a, b = S.build_samples(sp), S.build_samples(sp)
    check([x["errors"] for x in a] == [x["errors"] for x in b], "the design is the same for a seed")
    sp.seed += 1
    c = S.build_samples(sp)
    check([x["errors"] for x in a] != [x["errors"] for x in c], "another seed, another design")
    u = S.unit_design(50, 3, 5, "lhs")
    strata = np.floor(u * 50).astype(int)
    check(all(sorted(strata[:, j]) == list(range(50)) for j in range(3)),
          "LHS: one point in each of the 50 strata of every column")
    p = S.Param(dist="normal", mode="relative", mean=0.0, sigma=0.1, lo=None, hi=None, round=False,
                median=1.0, low=None, high=None)
    check(abs(p.value(2.0, 0.8413447460685429) - 2.2) < 1e-9, "normal relative: +1 sigma = x (1 + 0.1)")
    p.dist, p.median, p.sigma = "lognormal", 1.0, 0.5
    check(abs(p.value(2.0, 0.5) - 2.0) < 1e-12 and p.value(2.0, 0.9) > 2.0, "lognormal relative: median 1")
    p.dist, p.mode, p.low, p.high = "uniform", "absolute", -1.0, 3.0
    check(abs(p.value(10.0, 0.25) - 10.0) < 1e-12, "uniform absolute: nominal + U(low, high)")
    p.round, p.lo = True, 0
    check(p.value(0.0, 0.01) == 0 and isinstance(p.value(0.0, 0.99), int), "round and min clamp")
    # The generated files carry the draws: a shared draw scales every leaf of its paths by one factor.
    s0 = a[0]
    f = s0["values"]["link_mass"] / 0.2
    check(abs(s0["robot"]["links"]["crank_mass_kg"][1] / 0.15 - f) < 1e-12 and
          abs(s0["robot"]["links"]["distal_link_mass_kg"] / 0.25 - f) < 1e-12,
          "one draw for all leaves of a parameter's paths")
    offs = [j.get("encoder_zero_offset_rad") for j in s0["robot"]["legs"][0]["actuated_joints"]]
    check(len(set(offs)) == 3, "per_element: one draw per joint")
    check(s0["scenario"]["plant"]["drive_latency_cycles"] >= 0, "bench key created in the scenario")


def case_src(rapr, work):
    import numpy as np
    from rapr_sweep.analysis import src
    rng = np.random.default_rng(3)
    X = rng.normal(size=(400, 3)) * [1.0, 2.0, 0.5]
    y = 3.0 * X[:, 0] - 1.0 * X[:, 1] + 0.0 * X[:, 2] + rng.normal(scale=0.1, size=400)
    b, r2 = src(X, y)
    sy = y.std(ddof=1)
    expect = np.array([3.0 * 1.0, -1.0 * 2.0, 0.0]) / sy
    check(np.allclose(b, expect, atol=0.02), f"SRC recovers b_j sd(x_j) / sd(y): {b} vs {expect}")
    check(r2 > 0.99, f"R^2 of a linear model near 1 ({r2:.4f})")
    check(np.isnan(src(np.ones((10, 2)), np.ones(10))[0]).all(), "no spread: NaN, not a number")


def case_tiny(rapr, work):
    a = fresh(os.path.join(work, "tiny_a"))
    b = fresh(os.path.join(work, "tiny_b"))
    sweep(rapr, TINY, "--out", a, "--workers", "2")
    sweep(rapr, TINY, "--out", b, "--workers", "2", "--no-analysis", "--keep-logs")
    ra, rb = rows(a), rows(b)
    logs = sorted(os.listdir(os.path.join(b, "logs")))
    check(logs == ["nominal.csv.zst"] + [f"sample_{i:05d}.csv.zst" for i in range(8)],
          "--keep-logs: every run's log came back from its worker")
    check(all(open(os.path.join(b, "logs", f), "rb").read(4) == b"\x28\xb5\x2f\xfd" for f in logs),
          "the logs are zstd frames")
    check(sorted(r["id"] for r in ra) == list(range(8)), "8 samples, each once")
    nom = [r for r in rows(a, True) if r["id"] == -1]
    check(len(nom) == 1 and all(v == 0 for v in nom[0]["errors"].values()),
          "one nominal run (id -1), every error 0")
    check(all(r["rc"] in (0, 1) for r in ra), "every sample ran (exit 0 or 1)")
    ma = {r["id"]: r["metrics"] for r in ra}
    mb = {r["id"]: r["metrics"] for r in rb}
    check(ma == mb, "the same metrics in two runs of the same seed (any order of completion)")
    check(len({json.dumps(m, sort_keys=True) for m in ma.values()}) == 8,
          "the 8 samples differ (the parameters reach the plant)")
    lat = {r["id"]: r["values"]["latency"] for r in ra}
    check(len(set(lat.values())) > 1, "latency varies across samples")
    for f in ("results.csv", "sweep.md", "summary.json", "sweep_drift_max_m.png"):
        check(os.path.exists(os.path.join(a, f)), f"wrote {f}")
    with open(os.path.join(a, "results.csv")) as f:
        lines = f.read().strip().split("\n")
    check(len(lines) == 10, "results.csv: a header, 8 samples and the nominal run")
    summ = json.load(open(os.path.join(a, "summary.json")))
    holds = sum(1 for r in ra if r["assertions_hold"])
    check(abs(summ["failure_rate"] - (1 - holds / 8)) < 1e-12, "failure rate = share of failed assertions")
    json.dump(ma, open(os.path.join(work, "tiny_reference.json"), "w"))


def case_kill(rapr, work):
    d = fresh(os.path.join(work, "kill"))
    sweep(rapr, TINY, "--out", d, "--workers", "2", "--no-analysis", "--test-kill-worker-after", "1")
    kf = os.path.join(d, "killed_worker.json")
    check(os.path.exists(kf), "a worker was killed mid-sweep")
    if not os.path.exists(kf):
        return
    killed = json.load(open(kf))
    ids = [int(k.rsplit("-", 1)[1]) for k in killed["keys"] if k.rsplit("-", 1)[1].isdigit()]
    check(len(ids) >= 1, f"the killed worker held tasks: samples {ids}")
    r = rows(d)
    check(sorted(x["id"] for x in r) == list(range(8)), "nothing lost, nothing duplicated")
    by = {x["id"]: x for x in r}
    check(all(by[i]["pid"] != killed["pid"] for i in ids),
          "the killed worker's samples ran again in another worker process")
    ref = os.path.join(work, "tiny_reference.json")
    if not os.path.exists(ref):
        b = fresh(os.path.join(work, "kill_ref"))
        sweep(rapr, TINY, "--out", b, "--workers", "2", "--no-analysis")
        json.dump({x["id"]: x["metrics"] for x in rows(b)}, open(ref, "w"))
    m = {str(x["id"]): x["metrics"] for x in r}
    check(m == json.load(open(ref)), "the same metrics as a sweep without the kill")


def case_resume(rapr, work):
    d = fresh(os.path.join(work, "resume"))
    sweep(rapr, TINY, "--out", d, "--workers", "1", "--no-analysis", "--limit", "4")
    first = rows(d)
    check(sorted(x["id"] for x in first) == [0, 1, 2, 3], "--limit 4: the first four samples")
    with open(os.path.join(d, "results.jsonl"), "a") as f:
        f.write('{"id": 5, "rc": 0, "trunc')  # a line cut by a killed driver
    out = sweep(rapr, TINY, "--out", d, "--workers", "1", "--no-analysis")
    check("4 already finished" in out and "4 to run" in out, "the rerun skips the finished four")
    r = rows(d)
    check(sorted(x["id"] for x in r) == list(range(8)), "all 8, none twice")
    old = {x["id"]: (x["pid"], x["wall_s"]) for x in first}
    check(all((x["pid"], x["wall_s"]) == old[x["id"]] for x in r if x["id"] in old),
          "the finished samples were not run again")
    out = sweep(rapr, TINY, "--out", d, "--workers", "1", "--no-analysis")
    check("0 to run" in out, "a third run has nothing to do")
    other = os.path.join(work, "other.yaml")
    with open(TINY) as f:
        text = f.read().replace("seed: 7", "seed: 8").replace("scenario: short.yaml",
                                                             f"scenario: {HERE}/short.yaml")
    with open(other, "w") as f:
        f.write(text)
    out = sweep(rapr, other, "--out", d, "--no-analysis", expect=2)
    check("another sweep" in out, "another sweep's folder is refused (exit 2)")


BAD = [
    ("unknown_key", "samplez: 8\n", "samplez", "unknown key"),
    ("bad_dist", None, "plant[0].dist", "expected one of normal"),
    ("no_path", None, "plant[1].path", "does not exist"),
    ("neg_sigma", None, "plant[0].sigma", "must be > 0"),
    ("malformed", "plant: [\n", "", "malformed YAML"),
    ("bad_metric", "metrics: [no_such_metric]\n", "metrics[0]", "unknown metric"),
    ("uniform_order", None, "plant[0].high", "must be > low"),
]


def case_bad(rapr, work):
    base = f"""name: bad
scenario: {HERE}/short.yaml
samples: 4
seed: 1
"""
    plants = {
        "bad_dist": "plant:\n  - {path: platform.mass_kg, dist: gauss, sigma: 0.1}\n",
        "no_path": "plant:\n  - {path: platform.mass_kg, dist: normal, sigma: 0.1}\n"
                   "  - {path: platform.mass_lb, dist: normal, sigma: 0.1}\n",
        "neg_sigma": "plant:\n  - {path: platform.mass_kg, dist: normal, sigma: -0.1}\n",
        "uniform_order": "plant:\n  - path: platform.mass_kg\n    dist: uniform\n    low: 0.1\n"
                         "    high: -0.1\n",
    }
    ok_plant = "plant:\n  - {path: platform.mass_kg, dist: normal, sigma: 0.1}\n"
    for name, extra, key, what in BAD:
        text = base + (plants.get(name) or ok_plant) + (extra or "")
        path = os.path.join(work, f"bad_{name}.yaml")
        with open(path, "w") as f:
            f.write(text)
        lines = text.split("\n")
        out = sweep(rapr, path, "--check", expect=2)
        # The line the message names holds the key (or, for YAML errors, exists).
        import re
        m = re.search(re.escape(path) + r":(\d+)(?:: ([^:]+))?: (.*)", out)
        check(m is not None, f"{name}: the message names file:line ({out.strip()[:160]})")
        if not m:
            continue
        line = int(m.group(1))
        check(1 <= line <= len(lines), f"{name}: line {line} is in the file")
        if key:
            check(m.group(2) == key, f"{name}: key {m.group(2)!r} == {key!r}")
            leaf = re.split(r"[.\[]", key.rstrip("]"))[-1]
            check(leaf in lines[line - 1] or leaf.isdigit(), f"{name}: line {line} holds '{leaf}'")
        check(what in out, f"{name}: says '{what}'")
    # `rapr sweep` passes through to the driver (exit codes included).
    p = subprocess.run([rapr, "sweep", os.path.join(work, "bad_unknown_key.yaml"), "--check"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    check(p.returncode == 2 and b"samplez" in p.stderr, "rapr sweep: a bad file exits 2 naming the key")
    p = subprocess.run([rapr, "sweep", TINY, "--check"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    check(p.returncode == 0 and b"8 samples" in p.stdout, "rapr sweep TINY --check: ok")
    # The bench keys of the scenario are validated by rapr run (file, key, line; exit 2).
    sc = os.path.join(work, "bad_latency.yaml")
    with open(os.path.join(HERE, "short.yaml")) as f:
        t = f.read()
    with open(sc, "w") as f:
        f.write(t + "plant:\n  drive_latency_cycles: 2.5\n")
    p = subprocess.run([rapr, "run", sc, "--out", os.path.join(work, "bad_run"), "--quiet"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    check(p.returncode == 2 and b"drive_latency_cycles" in p.stderr, "rapr run: a bad latency exits 2")
    with open(sc, "w") as f:
        f.write(t + "drives: canopen\nplant:\n  encoder_noise_counts: 2\n")
    p = subprocess.run([rapr, "run", sc, "--out", os.path.join(work, "bad_run"), "--quiet"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    check(p.returncode == 2 and b"drives: ideal" in p.stderr, "rapr run: bench keys need ideal drives")


def main():
    case, rapr, work = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    os.makedirs(work, exist_ok=True)
    globals()["case_" + case](rapr, work)
    print(f"{case}: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
