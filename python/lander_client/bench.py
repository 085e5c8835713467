# Copyright 2026 The Lunar Lander Service Authors.
"""`python3 -m lander_client.bench`: env steps per second of RemoteVectorEnv at batch 1, 16,
64 and 256 over one and several streams, side by side in the same run with the C++ client's
remote figure and in-process LocalVectorEnv figure (`lander-client bench`, sessions=1, same
batches) and `lander-sim bench`, and Gymnasium's SyncVectorEnv/AsyncVectorEnv where gymnasium
is importable. Measurements take turns in rounds so that load changes on a shared machine
hit every column alike. Prints a table and the issue's targets (not asserted).

With --journal-overhead it measures instead the cost of resumption's journal: the same
batches with resume=True and resume=False side by side (unary steps, one stream), and the
ratio (issue 17's target: at most 2% fewer env steps/s).

Without --address it starts its own lander-server on a free loopback port (found as
--server-binary, $LANDER_SERVER_BINARY, `lander-server` on PATH, or build/server/).
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import lander_client
from lander_client import lander_pb2 as pb

# Measured by the author on this 2-core machine; printed for reference only.
GYMNASIUM_REFERENCE = {"single env": 28000, "SyncVectorEnv(16)": 26000,
                       "AsyncVectorEnv(16)": 7000}


def _find(name, given, env_var, build_path):
    for candidate in (given, os.environ.get(env_var), shutil.which(name),
                      os.path.join(os.getcwd(), build_path)):
        if candidate and os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return candidate
    return None


class _LocalServer:
    def __init__(self, binary):
        self.process = subprocess.Popen([binary, "--listen", "127.0.0.1:0", "--metrics",
                                         "127.0.0.1:0"], stdout=subprocess.PIPE,
                                        stderr=subprocess.DEVNULL, text=True)
        line = self.process.stdout.readline().split()
        fields = dict(f.split("=", 1) for f in line if "=" in f)
        if "grpc" not in fields:
            self.process.kill()
            raise SystemExit(f"lander-server {binary} did not start")
        self.address = fields["grpc"]

    def stop(self):
        self.process.terminate()
        self.process.wait(timeout=15)


def _python_cell(envs, seconds, actions):
    """Env steps/s of envs.step over `seconds`, cycling through pre-drawn random actions."""
    steps, start = 0, time.perf_counter()
    deadline = start + seconds
    while True:
        envs.step(actions[steps % len(actions)])
        steps += 1
        if steps % 4 == 0 and time.perf_counter() >= deadline:
            break
    return steps * envs.num_envs / (time.perf_counter() - start)


def _python_floor(address, seconds):
    """p50 round trip of a session GetSpec from Python (no env work): the RPC floor."""
    envs = lander_client.RemoteVectorEnv(1, address)
    session = envs._parts[0].session
    request = pb.SessionRequest(get_spec=pb.GetSpecRequest()).SerializeToString()
    times, deadline = [], time.perf_counter() + seconds
    while time.perf_counter() < deadline:
        t = time.perf_counter()
        session.send(request)
        session.receive()
        times.append(time.perf_counter() - t)
    envs.close()
    return float(np.median(times) * 1e6)


def _cpp_bench(client, address, batches, seconds):
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        subprocess.run([client, "--server", address, "bench", "--seconds", str(seconds),
                        "--rounds", "1", "--warmup-seconds", "0.1", "--batches",
                        ",".join(map(str, batches)), "--sessions", "1", "--pipeline", "0",
                        "--json", out.name], check=True, stdout=subprocess.DEVNULL)
        return json.load(open(out.name))


def _gymnasium_cells(batches, seconds):
    try:
        import gymnasium
        gymnasium.make("LunarLander-v3").close()
    except Exception as error:  # not installed, or without Box2D
        return None, f"{type(error).__name__}: {error}"
    figures = {}
    for mode in ("sync", "async"):
        for b in batches:
            envs = gymnasium.make_vec("LunarLander-v3", num_envs=b, vectorization_mode=mode)
            envs.reset(seed=0)
            envs.action_space.seed(0)
            actions = [envs.action_space.sample() for _ in range(64)]
            figures[(mode, b)] = _python_cell(envs, seconds, actions)
            envs.close()
    return figures, None


def _columns(args):
    """(step_transport, streams) per Python column."""
    return [(t, s) for t in args.transports for s in args.streams]


def _mean(values):
    return float(np.mean(values)) if values else float("nan")


def run(args):
    server = None
    address = args.address
    if not address:
        binary = _find("lander-server", args.server_binary, "LANDER_SERVER_BINARY",
                       "build/server/lander-server")
        if binary is None:
            raise SystemExit("no lander-server found: pass --address or --server-binary")
        server = _LocalServer(binary)
        address = server.address
    client = _find("lander-client", args.cpp_client, "LANDER_CLIENT_BINARY",
                   "build/client/lander-client")
    sim = _find("lander-sim", args.sim, "LANDER_SIM_BINARY", "build/server/sim/lander-sim")
    try:
        if args.journal_overhead:
            return _measure_journal(args, address)
        return _measure(args, address, client, sim)
    finally:
        if server is not None:
            server.stop()


def _measure(args, address, client, sim):
    rng = np.random.default_rng(0)
    slice_seconds = args.seconds / args.rounds
    python = {}  # (batch, transport, streams) -> [steps/s per round]
    cpp = {"remote": {}, "local": {}}
    envs = {}
    for b in args.batches:
        for t, s in _columns(args):
            if s <= b:
                # A client id per column: all columns together exceed one client's quota.
                envs[(b, t, s)] = lander_client.RemoteVectorEnv(
                    b, address, streams=s, step_transport=t, client_id=f"bench-{b}-{t}-{s}")
                envs[(b, t, s)].reset(seed=0)
    actions = {b: [rng.integers(0, 4, b) for _ in range(64)] for b in args.batches}
    try:
        for key, env in envs.items():  # warm-up: connections, allocations
            _python_cell(env, 0.1, actions[key[0]])
        for _ in range(args.rounds):
            for key, env in envs.items():
                python.setdefault(key, []).append(
                    _python_cell(env, slice_seconds, actions[key[0]]))
            if client:
                report = _cpp_bench(client, address, args.batches, slice_seconds)
                for row in report["throughput"]:
                    cpp["remote"].setdefault(row["batch"], []).append(
                        row["remote_env_steps_per_s"])
                    cpp["local"].setdefault(row["batch"], []).append(
                        row["in_process_env_steps_per_s"])
                cpp["floor_us"] = report["latency"]["session_get_spec"]["p50_us"]
    finally:
        for env in envs.values():
            env.close()
    floor = _python_floor(address, 0.5)
    sim_lines = []
    if sim:
        out = subprocess.run([sim, "bench", "--seconds", str(min(1.0, args.seconds))],
                             capture_output=True, text=True).stdout
        sim_lines = [line for line in out.splitlines() if line.startswith(("(b)", "(c)"))]
    gym, gym_missing = _gymnasium_cells(args.batches, slice_seconds)
    return {"address": address,
            "python": {f"{b} {t} {s}": _mean(v) for (b, t, s), v in python.items()},
            "cpp_remote": {b: _mean(v) for b, v in cpp["remote"].items()},
            "cpp_in_process": {b: _mean(v) for b, v in cpp["local"].items()},
            "cpp_floor_us": cpp.get("floor_us"), "python_floor_us": floor,
            "lander_sim": sim_lines, "gymnasium": gym, "gymnasium_missing": gym_missing,
            "batches": args.batches, "columns": _columns(args), "seconds": args.seconds,
            "rounds": args.rounds, "cpp_client": client}


def _journal_cell(envs, seconds, actions):
    """(env steps/s, client CPU seconds per vector step) of envs.step over `seconds`."""
    cpu = time.process_time()
    steps_per_s = _python_cell(envs, seconds, actions)
    steps = steps_per_s * seconds / envs.num_envs
    return steps_per_s, (time.process_time() - cpu) / max(steps, 1)


def _measure_journal(args, address):
    """{batch: {"on": [(steps/s, cpu s/step) per round], "off": [...]}}: the journal on and
    off in turns, the order swapped every round so that neither always goes first."""
    rng = np.random.default_rng(0)
    slice_seconds = args.seconds / args.rounds
    envs = {(b, on): lander_client.RemoteVectorEnv(b, address, resume=on,
                                                   client_id=f"bench-journal-{b}-{on}")
            for b in args.batches for on in (True, False)}
    actions = {b: [rng.integers(0, 4, b) for _ in range(64)] for b in args.batches}
    figures = {b: {"on": [], "off": []} for b in args.batches}
    try:
        for (b, _), env in envs.items():
            env.reset(seed=0)
            _python_cell(env, 0.1, actions[b])
        for turn in range(args.rounds):
            for b in args.batches:
                for on in ((True, False) if turn % 2 else (False, True)):
                    figures[b]["on" if on else "off"].append(
                        _journal_cell(envs[(b, on)], slice_seconds, actions[b]))
        journaled = {b: envs[(b, True)]._journal is not None for b in args.batches}
    finally:
        for env in envs.values():
            env.close()
    return {"address": address, "journal": figures, "journaled": journaled,
            "seconds": args.seconds, "rounds": args.rounds, "load": os.getloadavg()}


def report_journal(r, out=sys.stdout):
    p = print
    p(f"lander_client bench --journal-overhead: server {r['address']}, {os.cpu_count()} cores, "
      f"load average {r['load'][0]:.2f}, {r['seconds']:g} s per cell in {r['rounds']} turns, "
      f"unary steps, one stream, discrete random actions, autoreset NEXT_STEP", file=out)
    p("  batch  journal off  journal on  on/off (mean)  on/off (median of turns)  "
      "client CPU us/step off  on", file=out)
    for b, cells in r["journal"].items():
        on = np.array(cells["on"])
        off = np.array(cells["off"])
        ratios = on[:, 0] / off[:, 0]
        p(f"  {b:5d}  {off[:, 0].mean():11.0f}  {on[:, 0].mean():10.0f}  "
          f"{on[:, 0].mean() / off[:, 0].mean():13.3f}  {np.median(ratios):24.3f}  "
          f"{np.median(off[:, 1]) * 1e6:22.1f}  {np.median(on[:, 1]) * 1e6:3.1f}"
          + ("" if r["journaled"][b] else "  (server without resume: journal inactive)"),
          file=out)
    p("  (env steps/s; target: on/off >= 0.98 at batch 1 and 64; printed, not asserted)",
      file=out)


def report(r, out=sys.stdout):
    if "journal" in r:
        return report_journal(r, out)
    p = print
    p(f"lander_client bench: server {r['address']}, {os.cpu_count()} cores, {r['seconds']:g} s "
      f"per cell in {r['rounds']} turns, discrete random actions, autoreset NEXT_STEP", file=out)
    p(f"RPC floor (session GetSpec round trip, p50): Python {r['python_floor_us']:.1f} us, "
      f"C++ {r['cpp_floor_us'] or float('nan'):.1f} us\n", file=out)
    columns = r["columns"]
    head = "  batch " + "".join(f"  {f'py {t} x{s}':>15}" for t, s in columns)
    p(head + "   C++ remote  C++ in-proc  py 1st/C++  best py/C++", file=out)
    for b in r["batches"]:
        cells = [r["python"].get(f"{b} {t} {s}") for t, s in columns]
        line = f"  {b:5d} " + "".join(f"  {c:15.0f}" if c else f"  {'-':>15}" for c in cells)
        remote = r["cpp_remote"].get(b)
        local = r["cpp_in_process"].get(b)
        best = max(c for c in cells if c)
        if remote:
            line += (f"  {remote:11.0f}  {local:11.0f}  {cells[0] / remote:10.2f}"
                     f"  {best / remote:11.2f}")
        p(line, file=out)
    p("  (py T xS: RemoteVectorEnv with step_transport T over S streams; C++: lander-client "
      "bench, 1 session; in-proc: LocalVectorEnv, same batch)", file=out)
    for line in r["lander_sim"]:
        p(f"lander-sim bench {line}", file=out)
    p("", file=out)
    if r["gymnasium"]:
        for (mode, b), v in sorted(r["gymnasium"].items()):
            p(f"Gymnasium {mode} vector env, batch {b}: {v:.0f} env steps/s (measured now)",
              file=out)
        gym16 = max(r["gymnasium"].get(("sync", 16), 0), r["gymnasium"].get(("async", 16), 0))
        gym64 = max(r["gymnasium"].get(("sync", 64), 0), r["gymnasium"].get(("async", 64), 0))
        gym_label = "measured in this run"
    else:
        p(f"Gymnasium: not importable here ({r['gymnasium_missing']}); not measured.", file=out)
        p("  Reference figures from issue 10, NOT measured in this run: " + ", ".join(
            f"{k} ~{v / 1000:.0f}k" for k, v in GYMNASIUM_REFERENCE.items()) + " env steps/s",
          file=out)
        gym16 = gym64 = max(GYMNASIUM_REFERENCE["SyncVectorEnv(16)"],
                            GYMNASIUM_REFERENCE["AsyncVectorEnv(16)"])
        gym_label = "issue's reference figure, not measured"
    p("\ntargets (printed, not asserted):", file=out)

    def best_at(b):
        return max((v for k, v in r["python"].items() if k.startswith(f"{b} ")), default=0)

    cpp64 = r["cpp_remote"].get(64)
    for t in dict(columns):
        one64 = r["python"].get(f"64 {t} 1")
        if one64 and cpp64:
            ratio = one64 / cpp64
            p(f"  batch 64, one stream ({t} steps), Python / C++ remote >= 0.8: {ratio:.2f}  "
              f"{'met' if ratio >= 0.8 else 'MISSED'}", file=out)
    for b, want, gym in ((64, 2.0, gym64), (16, 1.2, gym16)):
        if best_at(b):
            ratio = best_at(b) / gym
            p(f"  batch {b}, best Python / Gymnasium's best vector env ({gym:.0f}, {gym_label}) "
              f">= {want}: {ratio:.2f}  {'met' if ratio >= want else 'MISSED'}", file=out)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m lander_client.bench",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--address", help="a running lander-server (default: start one)")
    parser.add_argument("--server-binary")
    parser.add_argument("--cpp-client", help="lander-client, for the C++ figures")
    parser.add_argument("--sim", help="lander-sim, for the in-process figures")
    parser.add_argument("--seconds", type=float, default=2.0, help="measured time per cell")
    parser.add_argument("--rounds", type=int, default=4, help="turns each cell is split into")
    parser.add_argument("--batches", default="1,16,64,256")
    parser.add_argument("--streams", default="1,2")
    parser.add_argument("--transports", default="unary,session",
                        help="RemoteVectorEnv step_transport values to measure")
    parser.add_argument("--journal-overhead", action="store_true",
                        help="measure resume=True against resume=False instead")
    parser.add_argument("--json", help="also write the figures here")
    args = parser.parse_args(argv)
    args.batches = [int(b) for b in args.batches.split(",")]
    args.streams = [int(s) for s in args.streams.split(",")]
    args.transports = args.transports.split(",")
    result = run(args)
    report(result)
    if args.json:
        serializable = dict(result)
        if result.get("gymnasium"):
            serializable["gymnasium"] = {f"{m}x{b}": v for (m, b), v in result["gymnasium"].items()}
        with open(args.json, "w") as f:
            json.dump(serializable, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
