"""`rapr sweep SPEC.yaml` / scripts/rapr-sweep: the driver.

Exit codes (hil/exit_codes.h): 0 the sweep ran (failed samples are results, not errors), 2 bad input
(the sweep file: file, key and line), 3 environment (no Dask, no rapr, a sample that crashed rapr
more often than the retries allow), 130 interrupted (the finished samples are kept: rerun to resume).
"""
import argparse
import json
import logging
import os
import shutil
import signal
import subprocess
import sys
import time

from . import spec as spec_mod
from . import runner

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def _repo_root():
    env = os.environ.get("RAPR_SOURCE_DIR")
    if env:
        return os.path.abspath(env)
    return os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def _rapr_bin(root, given):
    for c in (given, os.environ.get("RAPR_BIN"), os.path.join(root, "build/hil/rapr")):
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    return None


def _known_metrics(rapr):
    try:
        out = subprocess.run([rapr, "run", "--list-metrics"], stdout=subprocess.PIPE, check=True,
                             timeout=60).stdout.decode()
        return set(out.split())
    except (OSError, subprocess.SubprocessError):
        return None


class Progress:
    def __init__(self, total, done, quiet):
        self.total, self.done, self.failed, self.quiet = total, done, 0, quiet
        self.t0 = time.monotonic()
        self.started = done
        self.tty = sys.stderr.isatty()
        self.last_pct = -1

    def step(self, failed):
        self.done += 1
        self.failed += int(failed)
        if self.quiet:
            return
        el = time.monotonic() - self.t0
        rate = (self.done - self.started) / el if el > 0 else 0
        eta = (self.total - self.done) / rate if rate > 0 else 0
        width = 30
        fill = int(width * self.done / self.total)
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} samples, "
                f"{self.failed} failing, {rate:.2f}/s, ETA {eta:.0f} s")
        if self.tty:
            sys.stderr.write("\r" + line)
            if self.done == self.total:
                sys.stderr.write("\n")
        else:
            pct = int(10 * self.done / self.total)
            if pct != self.last_pct or self.done == self.total:
                self.last_pct = pct
                sys.stderr.write(line + "\n")
        sys.stderr.flush()


class ResultStore:
    """results.jsonl (the truth: one line per finished sample) and results.csv (rewritten from it at
    start, then appended), both flushed per sample. A rerun reads results.jsonl and skips those ids;
    a partial last line (a killed driver) is dropped."""

    def __init__(self, out, spec, fresh, metric_names=None):
        self.out, self.spec = out, spec
        self.metric_names = sorted(metric_names or [])
        os.makedirs(out, exist_ok=True)
        meta_path = os.path.join(out, "sweep.json")
        self.jsonl = os.path.join(out, "results.jsonl")
        self.csv = os.path.join(out, "results.csv")
        if fresh:
            for f in (self.jsonl, self.csv, meta_path):
                if os.path.exists(f):
                    os.remove(f)
            shutil.rmtree(os.path.join(out, "logs"), ignore_errors=True)
        if os.path.exists(meta_path):
            with open(meta_path) as f:
                meta = json.load(f)
            if meta.get("hash") != spec.hash:
                raise spec_mod.SpecError(
                    spec.file, "", 0,
                    f"{out} holds results of another sweep (hash {meta.get('hash')} != {spec.hash}): "
                    "use --fresh or another --out")
        with open(meta_path, "w") as f:
            json.dump({"name": spec.name, "hash": spec.hash, "file": spec.file,
                       "samples": spec.samples, "seed": spec.seed, "sampling": spec.sampling}, f,
                      indent=1)
        self.rows = {}
        if os.path.exists(self.jsonl):
            with open(self.jsonl) as f:
                lines = f.read().split("\n")
            for ln in lines:
                if not ln.strip():
                    continue
                try:
                    r = json.loads(ln)
                except json.JSONDecodeError:
                    continue  # a line cut by a kill
                if r.get("hash") == spec.hash and r["id"] not in self.rows:
                    self.rows[r["id"]] = r
            with open(self.jsonl, "w") as f:  # drop a cut line and duplicates
                for i in sorted(self.rows):
                    f.write(json.dumps(self.rows[i]) + "\n")
        self.columns = None
        self._rewrite_csv()
        self.jf = open(self.jsonl, "a")
        self.cf = open(self.csv, "a")

    def _flat(self, r):
        d = {"id": r["id"], "rc": r["rc"], "assertions_hold": r.get("assertions_hold"),
             "wall_s": round(r.get("wall_s", 0), 3), "host": r.get("host", ""),
             "attempt_pid": r.get("pid", "")}
        for k, v in r.get("errors", {}).items():
            d["err:" + k] = v
        for k, v in r.get("values", {}).items():
            d["val:" + k] = v
        for k, v in (r.get("metrics") or {}).items():
            d[k] = v
        for a in r.get("assertions") or []:
            d["pass:" + a["metric"]] = a["pass"]
        return d

    def _columns_for(self, flat):
        # Fixed by the spec (design columns, every metric rapr knows, the scenario's assertions) so a
        # first row without metrics (a crashed run) does not shorten the header.
        cols = ["id", "rc", "assertions_hold", "wall_s", "host", "attempt_pid"]
        for p in self.spec.params:
            cols += ["err:" + c for c in p.columns]
        for p in self.spec.params:
            cols += ["val:" + c for c in p.columns]
        names = self.metric_names or sorted((flat.keys() - set(cols)) - {
            k for k in flat if k.startswith(("err:", "val:", "pass:"))})
        cols += names
        cols += ["pass:" + a for a in (self.spec.scenario.get("assertions") or {})]
        return cols

    def _csv_line(self, flat):
        return ",".join(_csv_cell(flat.get(c, "")) for c in self.columns) + "\n"

    def _rewrite_csv(self):
        with open(self.csv, "w") as f:
            for i in sorted(self.rows):
                flat = self._flat(self.rows[i])
                if self.columns is None:
                    self.columns = self._columns_for(flat)
                    f.write(",".join(self.columns) + "\n")
                f.write(self._csv_line(flat))

    def add(self, r):
        if r["id"] in self.rows:
            return False  # never twice
        r["hash"] = self.spec.hash
        log = r.pop("log", None)
        if log is not None:
            d = os.path.join(self.out, "logs")
            os.makedirs(d, exist_ok=True)
            name = f"sample_{r['id']:05d}" if r["id"] >= 0 else "nominal"
            with open(os.path.join(d, name + ".csv.zst"), "wb") as f:
                f.write(log)
        self.rows[r["id"]] = r
        self.jf.write(json.dumps(r) + "\n")
        self.jf.flush()
        flat = self._flat(r)
        if self.columns is None:
            self.columns = self._columns_for(flat)
            self.cf.write(",".join(self.columns) + "\n")
        self.cf.write(self._csv_line(flat))
        self.cf.flush()
        return True

    def close(self):
        self.jf.close()
        self.cf.close()


def _csv_cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    s = str(v)
    if "," in s or '"' in s or "\n" in s:
        s = '"' + s.replace('"', '""') + '"'
    return s


def _jobs(spec, samples, args, rapr, root):
    for s in samples:
        yield s, {"id": s["id"], "robot": s["robot"], "scenario": s["scenario"], "rapr": rapr,
                  "root": root, "controller": spec.controller, "want_log": args.keep_logs,
                  "timeout_s": spec.timeout_s}


def _make_client(args):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        print("rapr sweep: Dask distributed is missing (python3-distributed; scripts/setup.sh)",
              file=sys.stderr)
        sys.exit(EXIT_INTERNAL)
    # Workers import rapr_sweep (hil/sweep): the spawned local workers inherit PYTHONPATH.
    here = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
    pp = os.environ.get("PYTHONPATH", "")
    if here not in pp.split(os.pathsep):
        os.environ["PYTHONPATH"] = here + (os.pathsep + pp if pp else "")
    if args.scheduler:
        client = Client(args.scheduler, timeout=args.connect_timeout)
        return client, None
    n = args.workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.CRITICAL)
    return Client(cluster), cluster


def _kill_one_worker(client, store_out, killed):
    """Test hook: SIGKILL the process of a worker that is running tasks; records which."""
    proc = client.processing()
    busy = [(w, ks) for w, ks in proc.items() if ks]
    if not busy:
        return False
    addr, keys = busy[0]
    pid = client.run(os.getpid, workers=[addr])[addr]
    os.kill(pid, signal.SIGKILL)
    killed.update({"worker": addr, "pid": pid, "keys": list(keys)})
    with open(os.path.join(store_out, "killed_worker.json"), "w") as f:
        json.dump(killed, f, indent=1)
    return True


def run_sweep(spec, args, rapr, root, known=None):
    from distributed import as_completed
    samples = spec_mod.build_samples(spec)
    if args.limit:
        samples = samples[: args.limit]
    store = ResultStore(args.out, spec, args.fresh, known)
    pending = [s for s in samples if s["id"] not in store.rows]
    n_pending = len(pending)
    if -1 not in store.rows:  # the nominal run: every parameter at its nominal value
        pending.append(spec_mod.nominal_sample(spec))
    print(f"sweep {spec.name}: {len(samples)} samples ({spec.sampling}, seed {spec.seed}), "
          f"{len(samples) - n_pending} already finished in {args.out}, {n_pending} to run"
          + (" + the nominal run" if len(pending) > n_pending else ""), file=sys.stderr)
    prog = Progress(len(samples) + 1, len(samples) + 1 - len(pending), args.quiet)
    interrupted = False
    if pending:
        client, cluster = _make_client(args)
        nw = len(client.scheduler_info()["workers"])
        print(f"dask: {args.scheduler or 'LocalCluster'}, {nw} workers", file=sys.stderr)
        by_id = {s["id"]: s for s in pending}
        futs = []
        for s, job in _jobs(spec, pending, args, rapr, root):
            futs.append(client.submit(runner.run_sample, job, key=f"rapr-sweep-{spec.hash}-{s['id'] if s['id'] >= 0 else 'nominal'}",
                                      pure=False, retries=args.retries))
        killed = {}
        try:
            ac = as_completed(futs)
            n_done = 0
            for fut in ac:
                try:
                    r = fut.result()
                except Exception as e:  # the task itself raised (after its retries)
                    print(f"\nrapr sweep: a task failed: {e!r}", file=sys.stderr)
                    continue
                s = by_id[r["id"]]
                r["errors"], r["values"] = s["errors"], s["values"]
                if r["rc"] not in (0, 1):
                    print(f"\nrapr sweep: sample {r['id']}: rapr exited {r['rc']}: "
                          f"{r['stderr'].strip()[-400:]}", file=sys.stderr)
                store.add(r)
                n_done += 1
                prog.step(not r.get("assertions_hold", False))
                if args.test_kill_worker_after and n_done == args.test_kill_worker_after and not killed:
                    _kill_one_worker(client, args.out, killed)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            for f in futs:
                f.cancel()
            client.close()
            if cluster:
                cluster.close()
    store.close()
    if interrupted:
        print(f"rapr sweep: interrupted; {len(store.rows)} samples kept in {args.out} "
              "(rerun to resume)", file=sys.stderr)
        return EXIT_INTERRUPTED, store
    missing = [s["id"] for s in samples + [{"id": -1}] if s["id"] not in store.rows]
    if missing:
        print(f"rapr sweep: {len(missing)} samples have no result (ids {missing[:10]}...)",
              file=sys.stderr)
        return EXIT_INTERNAL, store
    bad = [r for r in store.rows.values() if r["rc"] not in (0, 1)]
    if bad:
        print(f"rapr sweep: {len(bad)} samples could not run (rapr exit codes "
              f"{sorted(set(r['rc'] for r in bad))}; first: {bad[0]['stderr'].strip()[-300:]})",
              file=sys.stderr)
    return EXIT_OK, store


def _spin(n):
    x = 0
    for i in range(n):
        x += i * i
    return x


def _parallelism(nw, n=3_000_000):
    """What the machine gives right now: nw processes of a fixed CPU loop at once vs one alone
    (throughput ratio; nw on an idle nw-core machine)."""
    import multiprocessing as mp
    t0 = time.monotonic()
    _spin(n)
    t1 = time.monotonic() - t0
    with mp.get_context("fork").Pool(nw) as pool:
        t0 = time.monotonic()
        pool.map(_spin, [n] * nw)
        tn = time.monotonic() - t0
    return nw * t1 / tn


def bench(spec, args, rapr, root):
    """Samples per second on the local cluster vs the same samples run one after another in this
    process, in the same run, interleaved (serial, dask, serial, dask) against the machine's load;
    the Dask overhead per task (no-op tasks); the parallelism the machine offers meanwhile."""
    from distributed import as_completed
    n = args.bench
    samples = spec_mod.build_samples(spec)[:n]
    jobs = [j for _, j in _jobs(spec, samples, args, rapr, root)]
    tc = time.monotonic()
    client, cluster = _make_client(args)
    nw = len(client.scheduler_info()["workers"])
    client.submit(runner.noop, 0, pure=False).result()  # workers up and importing rapr_sweep
    t_start = time.monotonic() - tc
    t_serial = t_par = 0.0
    serial, par, para = [], [], []
    for rep in range(2):
        para.append(_parallelism(nw))
        t0 = time.monotonic()
        serial = [runner.run_sample(j) for j in jobs]
        t_serial += time.monotonic() - t0
        t0 = time.monotonic()
        futs = [client.submit(runner.run_sample, j, pure=False) for j in jobs]
        par = [f.result() for f in as_completed(futs)]
        t_par += time.monotonic() - t0
    para.append(_parallelism(nw))
    m = 200
    t0 = time.monotonic()
    fs = client.map(runner.noop, range(m), pure=False)
    client.gather(fs)
    t_noop = (time.monotonic() - t0) / m
    client.close()
    if cluster:
        cluster.close()
    task_sum = sum(r["wall_s"] for r in par)
    same = all(
        a["metrics"] == b["metrics"]
        for a, b in zip(sorted(serial, key=lambda r: r["id"]), sorted(par, key=lambda r: r["id"])))
    overhead = (t_par / 2 * nw - task_sum) / n
    print(f"rapr sweep --bench {spec.name}: {n} samples x 2 rounds, {nw} workers "
          f"(load average {os.getloadavg()[0]:.1f})")
    print(f"  serial (one after another, this process): {t_serial:.2f} s = "
          f"{2 * n / t_serial:.3f} samples/s")
    print(f"  dask LocalCluster:                        {t_par:.2f} s = {2 * n / t_par:.3f} samples/s "
          f"(cluster start {t_start:.2f} s, not counted)")
    print(f"  speed-up: {t_serial / t_par:.2f}x (target >= 1.8x on 2 cores)")
    print(f"  the machine meanwhile: {nw} CPU loops at once vs one = "
          f"{', '.join(f'{p:.2f}x' for p in para)} (the most {nw} workers can get)")
    print(f"  dask overhead per task: {t_noop * 1e3:.2f} ms (no-op task round trip, {m} tasks); "
          f"worker time outside a sample: {overhead:.3f} s per sample")
    print(f"  same metrics serial vs dask: {'yes' if same else 'NO'}")
    return EXIT_OK if same else EXIT_FAILED


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="rapr sweep",
        description="Monte Carlo robustness sweep of a HIL scenario on Dask distributed "
        "(each sample: one `rapr run` with a generated plant robot file).")
    ap.add_argument("spec", help="sweep file (scenes/sweeps/*.yaml)")
    ap.add_argument("--out", help="output folder (default out/sweeps/NAME)")
    ap.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://HOST:8786 "
                    "(default: a LocalCluster with one worker process per core)")
    ap.add_argument("--workers", type=int, default=0, help="LocalCluster workers (default: cores)")
    ap.add_argument("--connect-timeout", default="30s")
    ap.add_argument("--rapr", help="the rapr executable (default $RAPR_BIN, else build/hil/rapr)")
    ap.add_argument("--fresh", action="store_true", help="discard finished samples in --out")
    ap.add_argument("--limit", type=int, default=0, help="run only the first N samples")
    ap.add_argument("--keep-logs", action="store_true",
                    help="return each run's log (csv.zst, every 10th tick) to OUT/logs/")
    ap.add_argument("--retries", type=int, default=1,
                    help="reruns of a task that raised (a lost worker's tasks are always rerun)")
    ap.add_argument("--no-analysis", action="store_true")
    ap.add_argument("--analyse-only", action="store_true", help="only (re)write the analysis")
    ap.add_argument("--check", action="store_true", help="validate the sweep file and exit")
    ap.add_argument("--bench", type=int, nargs="?", const=8, default=0, metavar="N",
                    help="benchmark: N samples serially vs on the local cluster (default 8)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--test-kill-worker-after", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    root = _repo_root()
    rapr = _rapr_bin(root, args.rapr)
    if rapr is None:
        print("rapr sweep: no rapr executable (build it, or --rapr / RAPR_BIN)", file=sys.stderr)
        return EXIT_INTERNAL
    try:
        known = _known_metrics(rapr)
        spec = spec_mod.load_spec(args.spec, root, known)
        if args.check:
            s = spec_mod.build_samples(spec)
            print(f"{args.spec}: ok: {len(spec.params)} parameters "
                  f"({sum(len(p.columns) for p in spec.params)} columns), {len(s)} samples")
            return EXIT_OK
        if args.limit < 0 or args.workers < 0 or args.bench < 0:
            raise spec_mod.SpecError("rapr sweep", "", 0, "--limit, --workers and --bench must be >= 0")
        args.out = args.out or os.path.join("out", "sweeps", spec.name)
        if args.bench:
            return bench(spec, args, rapr, root)
        if args.analyse_only:
            from . import analysis
            store = ResultStore(args.out, spec, False, known)
            store.close()
            analysis.write(spec, list(store.rows.values()), args.out)
            return EXIT_OK
        rc, store = run_sweep(spec, args, rapr, root, known)
    except spec_mod.SpecError as e:
        print(f"rapr sweep: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if rc == EXIT_OK and not args.no_analysis:
        from . import analysis
        rows = [store.rows[i] for i in sorted(store.rows)]
        path = analysis.write(spec, rows, args.out)
        print(f"sweep {spec.name}: {len(rows)} samples -> {args.out}/results.csv, {path}",
              file=sys.stderr)
    return rc
