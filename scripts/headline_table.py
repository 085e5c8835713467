# Copyright 2026 The Lunar Lander Service Authors.
"""The README's headline table from the outputs scripts/headline.sh left in its work folder.

    headline_table.py WORK [--markdown FILE]

Reads WORK/meta.txt (key=value lines: cpu, cores, commit, date, mode, load_before,
load_after), WORK/steps.tsv (one line per benchmark run: name, exit code, seconds, command)
and each benchmark's own output in WORK (JSON where the program writes it; the learner bench's
and fuzz.sh's fixed-format lines; lander-train's summary.txt and eval logs under the solve
folders). Prints the table as text. --markdown FILE writes it as Markdown: into FILE between
the lines `<!-- headline:begin -->` and `<!-- headline:end -->` when FILE has them (the
README), otherwise as the whole of FILE.

Every row of a benchmark that ran gets its figure, or "NOT MEASURED" with the step's exit
code and log; the exit status is 1 if any row is NOT MEASURED or its benchmark died of a
signal (exit code 128 or more), 0 otherwise. Figures are
printed, never compared with a target.
"""

import argparse
import glob
import json
import math
import os
import re
import statistics
import sys

BEGIN, END = "<!-- headline:begin -->", "<!-- headline:end -->"
# Gymnasium's own heuristic means over seeds 1000..1999 (docs/simulator.md, measured with
# Gymnasium 1.1 by hand): the reference the port is compared with, not measured here.
GYMNASIUM_HEURISTIC = {"discrete": 234.70, "continuous": 281.08}


class Missing(Exception):
    """A figure a benchmark should have produced is not in its output."""


def _load_json(work, name):
    path = os.path.join(work, name)
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as error:
        raise Missing(f"{name}: {error}") from None


def _num(value, what):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        raise Missing(f"no {what}")
    return value


def _k(x):
    """12,345 -> '12.3k'; 1,234,567 -> '1.23M'."""
    if x >= 1e6:
        return f"{x / 1e6:.2f}M"
    if x >= 1e4:
        return f"{x / 1e3:.0f}k"
    if x >= 1e3:
        return f"{x / 1e3:.1f}k"
    return f"{x:.0f}"


def _us(x):
    return f"{x:,.0f} µs" if x >= 1000 else f"{x:.1f} µs"


# --- one function per row: (work) -> figure text; raises Missing ---------------------------

def fidelity(work):
    s = _load_json(work, "replay.out")["summary"]
    n = _num(s.get("episodes"), "episodes")
    terrain, wind = s["terrain_mismatches"], s["wind_mismatches"]
    if terrain == 0 and wind == 0:
        return f"{n}/{n} episodes identical (terrain, wind)"
    return f"MISMATCHES in {n} episodes: terrain {terrain}, wind {wind}"


def heuristic(work):
    parts = []
    for variant in ("discrete", "continuous"):
        r = _load_json(work, f"heuristic_{variant}.out")
        parts.append(f"{_num(r.get('mean'), 'mean'):.2f} vs {GYMNASIUM_HEURISTIC[variant]:.2f} "
                     f"({variant})")
    return ", ".join(parts)


def simulator(work):
    r = _load_json(work, "sim.out")
    a = _num(r.get("world_steps_per_s"), "(a)")
    b = _num(r.get("env_steps_per_s"), "(b)")
    c = _num(r.get("threaded_steps_per_s"), "(c)")
    return (f"{b / a:.2f}; {c / b:.2f} on {r['threads']} threads "
            f"({_k(b)} env steps/s on one thread)")


def round_trip(work):
    lat = _load_json(work, "bench.json")["latency"]
    out = []
    for path, floor in (("session", "session_get_spec"), ("unary", "unary_get_spec")):
        step = _num(lat[path]["p50_us"], f"{path} p50")
        base = _num(lat[floor]["p50_us"], f"{floor} p50")
        out.append(f"{_us(step)} = ×{step / base:.2f} its floor ({_us(base)})")
    return "session " + out[0] + "; unary " + out[1]


def remote_ratio(work):
    rows = _load_json(work, "bench.json")["throughput"]
    parts = [f"{r['ratio']:.2f} ({r['sessions']} session{'s' if r['sessions'] > 1 else ''})"
             for r in rows if r["batch"] == 64]
    if not parts:
        raise Missing("no batch-64 row in bench.json")
    return ", ".join(parts)


def fairness(work):
    r = _load_json(work, "fairness.json")
    victim = _num(r["victim_step_beside"]["p99_us"], "victim p99")
    floor = _num(r["floor_beside"]["p99_us"], "floor p99")
    alone = _num(r["victim_step_alone"]["p99_us"], "victim p99 alone")
    floor_alone = _num(r["floor_alone"]["p99_us"], "floor p99 alone")
    return (f"×{victim / floor:.2f} of the bare RPC's p99 beside the same neighbour "
            f"(victim {_us(victim)}, RPC {_us(floor)}; alone {_us(alone)} and "
            f"{_us(floor_alone)}: ×{victim / alone:.1f} and ×{floor / floor_alone:.1f} of alone)")


def python_client(work):
    r = _load_json(work, "python.json")
    cpp = _num(r["cpp_remote"].get("64"), "C++ remote at batch 64")
    parts = []
    for transport in ("unary", "session"):
        py = r["python"].get(f"64 {transport} 1")
        if py:
            parts.append(f"{py / cpp:.2f}× ({transport} steps)")
    if not parts:
        raise Missing("no Python figure at batch 64 on one stream")
    return ", ".join(parts)


def _last_eval(path):
    """(mode, episodes, mean, n >= 200, min) of an eval log's summary line, or None."""
    pattern = re.compile(r"Mean reward over (\d+) (\w+) episodes(?: \(temperature [\d.e+-]+\))?: "
                         r"(-?[\d.]+) \+- [\d.]+ "
                         r"\(min (-?[\d.]+), max -?[\d.]+, (\d+) of \d+ >= 200\)")
    found = None
    with open(path, errors="replace") as f:
        for line in f:
            m = pattern.search(line)
            if m:
                found = (m.group(2), int(m.group(1)), float(m.group(3)), int(m.group(5)),
                         float(m.group(4)))
    return found


def _solve(work, folder):
    """Per-seed training figures from the folders solve.sh left (summary.txt, eval logs):
    FOLDER/seed-N, or FOLDER/VARIANT/seed-N where solve.sh runs variants in one call."""
    seeds = (glob.glob(os.path.join(work, folder, "seed-*")) or
             glob.glob(os.path.join(work, folder, "*", "seed-*")))
    seeds.sort(key=lambda d: int(re.sub(r"\D", "", os.path.basename(d)) or 0))
    if not seeds:
        raise Missing(f"no seed folders in {folder}")
    runs = []
    for seed in seeds:
        try:
            with open(os.path.join(seed, "summary.txt")) as f:
                fields = dict(kv.split("=", 1) for kv in f.read().split() if "=" in kv)
        except OSError:
            raise Missing(f"{os.path.basename(seed)}: no summary.txt") from None
        # Every eval log of the seed (deterministic, and sampled where solve.sh runs one);
        # per mode, the one with the most episodes.
        evals = {}
        for log in glob.glob(os.path.join(seed, "*.log")):
            e = _last_eval(log)
            if e and (e[0] not in evals or e[1] > evals[e[0]][1]):
                evals[e[0]] = e
        if not evals:
            raise Missing(f"{os.path.basename(seed)}: no evaluation")
        solved = fields.get("solved") == "1"
        runs.append({"seed": os.path.basename(seed)[len("seed-"):], "solved": solved,
                     "steps": int(fields["solved_at_env_steps" if solved else "env_steps"]),
                     "wall": float(fields["solved_at_wall_seconds" if solved else
                                          "wall_seconds"]),
                     "total_wall": float(fields["wall_seconds"]), "evals": evals})
    return runs


def _training(work, folder):
    runs = _solve(work, folder)
    n = len(runs)
    names = ", ".join(r["seed"] for r in runs)
    solved = sum(r["solved"] for r in runs)
    text = (f"seed{'s' if n > 1 else ''} {names}: {solved}/{n} solved; median "
            f"{_k(statistics.median(r['steps'] for r in runs))} env steps, "
            f"{statistics.median(r['wall'] for r in runs):.1f} s to solve "
            f"(whole run {statistics.median(r['total_wall'] for r in runs):.1f} s)")
    modes = {"deterministic": "deterministic", "stochastic": "sampled"}
    for mode in ("stochastic", "deterministic"):
        found = [r["evals"][mode] for r in runs if mode in r["evals"]]
        if len(found) == n:
            episodes = found[0][1]
            share = sum(e[3] for e in found) / sum(e[1] for e in found)
            text += (f"; best.bin {modes[mode]} eval ({episodes} ep.) median "
                     f"{statistics.median(e[2] for e in found):.1f}, {share:.0%} ≥ 200, "
                     f"worst episode {min(e[4] for e in found):.1f}")
    return text


def training_fast(work):
    return _training(work, "train_fast")


def training_continuous(work):
    return _training(work, "train_continuous")


def learner(work):
    with open(os.path.join(work, "learner.out"), errors="replace") as f:
        m = re.search(r"throughput: ([\d.]+)M sample-gradients/s \(median\)", f.read())
    if not m:
        raise Missing("no throughput line in learner.out")
    return f"{float(m.group(1)):.2f}M sample-gradients/s"


def fuzz(work):
    parts, crashes, seconds = [], 0, 0
    with open(os.path.join(work, "fuzz.out"), errors="replace") as f:
        for line in f:
            cells = line.split(None, 4)
            if len(cells) == 5 and cells[1].isdigit():
                parts.append(f"{cells[0]} {int(float(cells[2])):,}/s")
                crashes += not cells[4].startswith("ok")
                seconds = max(seconds, int(cells[3]))  # a crash ends its target early
    if not parts:
        raise Missing("no target row in fuzz.out")
    return (f"{crashes} crash{'' if crashes == 1 else 'es'}; exec/s over about {seconds} s each: "
            + ", ".join(parts))


def _load(work):
    r = _load_json(work, "load.json")
    return r, ("0 errors" if r.get("errors") == 0 else "ERRORS (see load.log)")


def load_1000(work):
    r, errors = _load(work)
    rate = _num(r.get("s1000_env_steps_per_s"), "1,000-session rate")
    floor = _num(r.get("floor1000_round_trips_per_s"), "RPC floor rate")
    inproc = _num(r.get("in_process_2_threads_steps_per_s"), "in-process rate")
    p99 = _num(r.get("s1000_step_p99_us"), "p99")
    return (f"{errors}; {_k(rate)} env steps/s = ×{rate / floor:.2f} of the RPC floor "
            f"beside it ({_k(floor)} GetSpec round trips/s, no physics); p99 {p99 / 1000:.0f} ms; "
            f"in-process 2 threads {_k(inproc)}")


def load_100x100(work):
    r, errors = _load(work)
    rate = _num(r.get("s100x100_env_steps_per_s"), "100x100 rate")
    rss = _num(r.get("s100x100_peak_rss_mib"), "peak RSS")
    envs = _num(r.get("s100x100_peak_envs"), "peak envs")
    return f"{errors}; {_k(rate)} env steps/s; peak RSS {rss:,.0f} MiB at {envs:,} live envs"


DOCS = "docs/"
# (step that produces it, what, figure function, link). A row whose step did not run this time
# (continuous training in --short, fuzzing without a fuzz build) is left out.
ROWS = [
    ("replay", "Seeds and terrain against Gymnasium's own recordings", fidelity,
     "simulator.md#fidelity-to-gymnasium-measured"),
    ("heuristic", "Heuristic controller, 1,000 seeds, mean return here vs Gymnasium's", heuristic,
     "simulator.md#fidelity-to-gymnasium-measured"),
    ("sim", "Env step vs bare `b2World::Step`; scaling on 2 threads", simulator,
     "simulator.md#simulator-speed-measured"),
    ("bench", "Single-env step round trip p50, session stream / unary, vs the RPC floor "
     "(GetSpec, no env) beside it", round_trip, "client.md#benchmark"),
    ("bench", "Remote / in-process env steps per second, batches of 64", remote_ratio,
     "client.md#benchmark"),
    ("fairness", "Fair sharing: a 1-env client's step p99 beside a neighbour stepping "
     "4 × 1,024 envs", fairness, "fair-sharing.md#figures"),
    ("python", "Python client, batch 64 on one stream, vs the C++ client in the same run",
     python_client, "python.md#benchmark"),
    ("train_fast", "`fast` preset against a server", training_fast, "trainer.md#benchmarks"),
    ("train_continuous", "`fast` preset, continuous lander (`--continuous`)",
     training_continuous, "trainer.md#solve-benchmark"),
    ("learner", "PPO learner, one thread", learner, "trainer.md#benchmarks"),
    ("fuzz", "Fuzzing under ASan+UBSan, `scripts/fuzz.sh`", fuzz, "robustness.md#fuzzing"),
    ("load", "1,000 sessions × 1 env, `client/bench/load.sh`", load_1000, "robustness.md#load"),
    ("load", "100 sessions × 100 envs (10,000 live envs), same command", load_100x100,
     "robustness.md#load"),
]


def read_meta(work):
    meta = {}
    with open(os.path.join(work, "meta.txt")) as f:
        for line in f:
            if "=" in line:
                key, value = line.rstrip("\n").split("=", 1)
                meta[key] = value
    steps = {}
    with open(os.path.join(work, "steps.tsv")) as f:
        for line in f:
            name, rc, seconds, command = line.rstrip("\n").split("\t", 3)
            steps[name] = {"rc": int(rc), "seconds": int(seconds), "command": command}
    return meta, steps


def build_rows(work, steps):
    """[(what, figure, link, ok)] for every row whose step ran."""
    rows = []
    for step, what, figure, link in ROWS:
        if step not in steps:
            continue
        s = steps[step]
        log = os.path.join(work, step + ".err")
        try:
            text, ok = figure(work), True
        except (Missing, OSError, KeyError, ValueError, TypeError) as error:
            text = f"NOT MEASURED: {error} (`{step}` exited {s['rc']}; log {log})"
            ok = False
        if ok and s["rc"] >= 128:  # figures, but a program died of a signal on the way
            text += f" (CRASHED: `{step}` exited {s['rc']}; log {log})"
            ok = False
        rows.append((what, text, link, ok))
    return rows


def caption(meta, steps):
    total = sum(s["seconds"] for s in steps.values())
    short = " --short" if meta.get("mode") == "short" else ""
    return (f"Measured by `scripts/headline.sh{short}` on {meta.get('cpu', '?')}, "
            f"{meta.get('cores', '?')} cores, at commit {meta.get('commit', '?')} on "
            f"{meta.get('date', '?')}, load average (1, 5, 15 min) "
            f"{meta.get('load_before', '?')} before and {meta.get('load_after', '?')} after "
            f"({total} s in all)")


def text_table(meta, steps, rows):
    lines = [caption(meta, steps) + ":", ""]
    width = max(len(what) for what, *_ in rows) if rows else 0
    for what, figure, _, _ in rows:
        lines.append(f"  {what:<{width}}  {figure}")
    return "\n".join(lines) + "\n"


def markdown_table(meta, steps, rows):
    lines = [caption(meta, steps) + "; each row links to the page with the table, the command "
             "and what it means.", "", "| What | Figure | Where |", "| --- | --- | --- |"]
    for what, figure, link, _ in rows:
        page = link.split(".md")[0]
        lines.append(f"| {what} | {figure.replace('|', '/')} | [{page}]({DOCS}{link}) |")
    return "\n".join(lines) + "\n"


def write_markdown(path, table):
    """Replaces the block between the markers in `path`, or writes `path` whole."""
    try:
        with open(path) as f:
            text = f.read()
    except FileNotFoundError:
        text = ""
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        text = f"{head}{BEGIN}\n{table}{END}{tail}"
    else:
        text = table
    with open(path, "w") as f:
        f.write(text)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("work")
    parser.add_argument("--markdown")
    args = parser.parse_args(argv)
    meta, steps = read_meta(args.work)
    rows = build_rows(args.work, steps)
    sys.stdout.write(text_table(meta, steps, rows))
    if args.markdown:
        write_markdown(args.markdown, markdown_table(meta, steps, rows))
    return 0 if all(ok for *_, ok in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
