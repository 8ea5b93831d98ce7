#!/usr/bin/env python3
# Usage: python tools/sweep_ray_overhead.py [REPO] [RUNS]  (needs phorce and ray installed;
# starts a local Ray head on 127.0.0.1 with a token of its own, stops it at the end)
"""Ray path overhead per task: the same sweep of near-empty runs (one 1 ms phase) locally and
over a local Ray head (127.0.0.1, 2 CPUs), in tasks of 1 run and of all runs."""
import os, subprocess, sys, time, shutil, json
from pathlib import Path
import phorce, ray

ROOT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1]
import socket
s_ = socket.socket(); s_.bind(("127.0.0.1", 0)); PORT = s_.getsockname()[1]; s_.close()
N = int(sys.argv[2]) if len(sys.argv) > 2 else 32
import tempfile
tmp = Path(tempfile.mkdtemp(prefix="phorce-ray-overhead-"))
f = tmp / "ovh.toml"
f.write_text(f'''
name = "ovh"
base = "{ROOT / 'scenarios' / 'paper-sim-a.toml'}"
samples = {N}
[[parameters]]
kind = "uniform"
key = "controller.force.kp"
low = 5.0
high = 15.0
[[parameters]]
kind = "list"
key = "phases[0].duration"
values = [0.001]
[collect]
figures = ["duration_s"]
''')
ray_cmd = str(Path(sys.executable).parent / "ray")
import secrets
tok = tmp / "tok"; tok.write_text(secrets.token_hex(32)); os.environ["RAY_AUTH_TOKEN_PATH"] = str(tok); os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
env = dict(os.environ)
subprocess.run([ray_cmd, "start", "--head", "--port", str(PORT), "--node-ip-address", "127.0.0.1", "--num-cpus", "2", "--include-dashboard", "false", "--disable-usage-stats"], env=env, check=True)
try:
    out = {}
    t = time.perf_counter(); phorce.sweep(f, tmp / "local", jobs=1); out["local_1_thread_s"] = time.perf_counter() - t
    t = time.perf_counter(); ray.init(address=f"127.0.0.1:{PORT}"); out["ray_init_s"] = time.perf_counter() - t
    for b in (N, 1):
        t = time.perf_counter(); r = phorce.sweep(f, tmp / f"ray-b{b}", address=f"127.0.0.1:{PORT}", batch_size=b)
        out[f"ray_batch{b}_s"] = time.perf_counter() - t; out[f"ray_batch{b}_tasks"] = r.tasks
        assert Path(r.table).read_text() == (tmp / "local" / "ovh" / "results.csv").read_text()
    out["runs"] = N
    # The N one-run tasks run on the head's 2 CPUs at once, so their wall time is not a sum:
    # 2 x that wall time is what the workers spent at most, less the runs' own time (the
    # local single-thread figure) is the overhead; per task, an upper bound.
    out["sweep_call_overhead_s"] = out[f"ray_batch{N}_s"] - out["local_1_thread_s"]
    out["task_overhead_bound_ms"] = 1e3 * (2 * out["ray_batch1_s"] - out["local_1_thread_s"]) / N
    print(json.dumps(out, indent=1))
finally:
    ray.shutdown()
    subprocess.run([ray_cmd, "stop"], env=env, capture_output=True)
