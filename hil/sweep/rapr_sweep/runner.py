"""One sample = one `rapr run`, on whichever host the task lands: the task carries the generated
robot file and scenario as data and returns the metrics (and the log's bytes when asked), so no
shared filesystem is needed. Each host needs the same checkout (scenes/) and a built rapr:
RAPR_BIN / RAPR_SOURCE_DIR in the worker's environment override the client's paths.
"""
import ctypes
import json
import os
import signal
import socket
import subprocess
import tempfile
import time

import yaml

_PR_SET_PDEATHSIG = 1


def _die_with_parent():
    # The rapr child dies with its worker (a killed worker leaves no orphan run behind).
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:
        pass
    os.nice(5)


def _abs_paths(scen, root):
    def fix(d, k):
        if isinstance(d, dict) and isinstance(d.get(k), str) and not os.path.isabs(d[k]):
            d[k] = os.path.join(root, d[k])

    fix(scen, "robot")
    fix(scen, "scene")
    fix(scen.get("plant"), "robot_file")
    fix(scen.get("controller"), "robot_file")


def run_sample(job):
    """Runs one sample. `job`: id, robot (data), scenario (data), rapr, root, controller
    ("nominal"|"plant"), want_log, timeout_s. Returns a dict (never raises for a failed run: the
    exit code and stderr are in it)."""
    rapr = os.environ.get("RAPR_BIN") or job["rapr"]
    root = os.environ.get("RAPR_SOURCE_DIR") or job["root"]
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix=f"rapr-sweep-{job['id']}-") as tmp:
        robot_path = os.path.join(tmp, "plant_robot.yaml")
        with open(robot_path, "w") as f:
            f.write(f"# rapr sweep sample {job['id']}: generated plant robot file\n")
            yaml.safe_dump(job["robot"], f, sort_keys=False)
        scen = json.loads(json.dumps(job["scenario"]))
        _abs_paths(scen, root)
        scen.setdefault("plant", {})
        scen["plant"]["robot_file"] = robot_path
        if job.get("controller") == "plant":
            scen.setdefault("controller", {})
            scen["controller"]["robot_file"] = robot_path
        scen_path = os.path.join(tmp, "scenario.yaml")
        with open(scen_path, "w") as f:
            yaml.safe_dump(scen, f, sort_keys=False)
        out = os.path.join(tmp, "out")
        cmd = [rapr, "run", scen_path, "--out", out, "--quiet"]
        if job.get("want_log"):
            cmd += ["--log-every", str(job.get("log_every", 10)), "--log-format", "csv.zst"]
        else:
            cmd += ["--log-every", "100000000"]
        env = dict(os.environ, RAPR_SOURCE_DIR=root)
        try:
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                               timeout=job.get("timeout_s", 900), preexec_fn=_die_with_parent)
            rc, stderr = p.returncode, p.stderr.decode(errors="replace")
        except subprocess.TimeoutExpired:
            rc, stderr = -1, f"timeout after {job.get('timeout_s')} s"
        res = {"id": job["id"], "rc": rc, "stderr": stderr[-2000:], "host": socket.gethostname(),
               "pid": os.getpid(), "wall_s": time.monotonic() - t0}
        mp = os.path.join(out, "metrics.json")
        if os.path.exists(mp):
            with open(mp) as f:
                m = json.load(f)
            res["metrics"] = m.get("metrics", {})
            res["assertions"] = m.get("assertions", [])
            res["assertions_hold"] = bool(m.get("assertions_hold"))
            res["completed"] = bool(m.get("completed"))
            res["run_error"] = m.get("error", "")
        if job.get("want_log"):
            lp = os.path.join(out, "log.csv.zst")
            if os.path.exists(lp):
                with open(lp, "rb") as f:
                    res["log"] = f.read()
        return res


def noop(x):
    """A task that does nothing (for the Dask overhead per task)."""
    return x
