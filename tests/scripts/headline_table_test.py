# Copyright 2026 The Lunar Lander Service Authors.
"""scripts/headline_table.py: every benchmark that ran gets its row, figures come from the
programs' real output formats, a missing or crashed figure fails, --markdown writes the
table (into the README's markers when the file has them)."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

TABLE = os.environ.get("LANDER_HEADLINE_TABLE",
                       os.path.join(os.path.dirname(__file__), "../../scripts/headline_table.py"))
SIM = os.environ.get("LANDER_SIM_BINARY")
LEARNER = os.environ.get("LANDER_LEARNER_BENCH")
DATA = os.path.join(os.path.dirname(__file__), "../data/lunar_lander_v3_episodes.jsonl")

LATENCY = {"calls": 10, "p50_us": 80.0, "p90_us": 90.0, "p99_us": 120.0, "mean_us": 85.0}


def _write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def _eval_line(episodes, mode, mean, good, temperature=""):
    return (f"Test Episode {episodes}, Total Reward: 250.00\nMean reward over {episodes} {mode} "
            f"episodes{temperature}: {mean:.2f} +- 20.00 (min 100.00, max 300.00, {good} of "
            f"{episodes} >= 200)\n")


def _seed(work, folder, seed, solved=True, sampled=False):
    d = os.path.join(work, folder, f"seed-{seed}")
    if solved:
        summary = (f"solved=1 interrupted=0 episodes=700 env_steps=400000 updates=20 "
                   f"solved_at_episode=500 solved_at_env_steps={100000 * seed} "
                   f"solved_at_wall_seconds={10.0 * seed} wall_seconds={30.0 * seed} "
                   f"mean100=230 best_validation=270.5")
    else:
        summary = ("solved=0 interrupted=0 episodes=900 env_steps=1000448 updates=60 "
                   "solved_at_episode=0 solved_at_env_steps=0 solved_at_wall_seconds=0 "
                   "wall_seconds=77.5 mean100=120")
    _write(os.path.join(d, "summary.txt"), summary + "\n")
    _write(os.path.join(d, "train.log"), "Solved at episode 500\n")
    _write(os.path.join(d, "eval.log"), _eval_line(100, "deterministic", 260.0 + seed, 95))
    if sampled:
        _write(os.path.join(d, "eval-sampled.log"), _eval_line(100, "stochastic", 250.0, 90))


def _run(args, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, timeout=60, **kwargs)


class HeadlineTableTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.work = self.tmp.name
        self.steps = []
        _write(os.path.join(self.work, "meta.txt"),
               "cpu=AMD EPYC 7B13\ncores=2\ncommit=abc1234+dirty\ndate=2026-12-18 03:00 UTC\n"
               "mode=short\nload_before=1.00 2.00 3.00\nload_after=4.00 5.00 6.00\n")
        self._fixture()

    def tearDown(self):
        self.tmp.cleanup()

    def _out(self, name, text, rc=0, step=None):
        _write(os.path.join(self.work, name), text)
        if step:
            self.steps.append((step, rc))

    def _fixture(self):
        w = self.work
        if SIM:  # the real programs' output, where they are built
            for name, args in (("replay.out", ["replay", "--reference", DATA, "--json"]),
                               ("sim.out", ["bench", "--seconds", "0.02", "--json"])):
                r = _run([SIM] + args)
                self.assertEqual(r.returncode, 0, r.stderr)
                self._out(name, r.stdout)
        else:
            self._out("replay.out", json.dumps({"summary": {
                "episodes": 80, "terrain_mismatches": 0, "wind_mismatches": 0}}))
            self._out("sim.out", json.dumps({"world_steps_per_s": 80000.0, "env_steps_per_s":
                                             78000.0, "threads": 2,
                                             "threaded_steps_per_s": 150000.0}))
        self.steps += [("replay", 0), ("sim", 0)]
        for variant, mean in (("discrete", 236.66), ("continuous", 281.33)):
            self._out(f"heuristic_{variant}.out", json.dumps({"n": 1000, "mean": mean}))
        self.steps.append(("heuristic", 0))
        self._out("bench.json", json.dumps({
            "latency": {k: LATENCY for k in ("session", "unary", "in_process", "session_get_spec",
                                             "unary_get_spec")},
            "throughput": [{"sessions": s, "batch": b, "ratio": 0.9}
                           for s in (1, 4) for b in (1, 64)]}), step="bench")
        self._out("fairness.json", json.dumps({
            "victim_step_alone": dict(LATENCY, p99_us=150.0),
            "victim_step_beside": dict(LATENCY, p99_us=3600.0),
            "floor_alone": dict(LATENCY, p99_us=140.0),
            "floor_beside": dict(LATENCY, p99_us=3000.0)}), step="fairness")
        self._out("python.json", json.dumps({"python": {"64 unary 1": 27000.0},
                                             "cpp_remote": {"64": 25000.0}}), step="python")
        for seed in (1, 2, 3):
            _seed(w, "train_fast", seed)
        self.steps.append(("train_fast", 0))
        if LEARNER:
            r = _run([LEARNER, "--updates", "2"])
            self.assertEqual(r.returncode, 0, r.stderr)
            self._out("learner.out", r.stdout, step="learner")
        else:
            self._out("learner.out", "  throughput: 1.03M sample-gradients/s (median), 1.06M "
                      "(best)\n", step="learner")
        # load.sh exits 1 when its own target is missed; the figures are still there.
        self._out("load.json", json.dumps({
            "seconds": 3, "in_process_2_threads_steps_per_s": 150000, "errors": 0,
            "s1000_env_steps_per_s": 30000, "s1000_step_p99_us": 49000,
            "floor1000_round_trips_per_s": 50000, "s100x100_env_steps_per_s": 100000,
            "s100x100_peak_rss_mib": 1138.5, "s100x100_peak_envs": 10000}), rc=1, step="load")

    def _table(self, *extra):
        with open(os.path.join(self.work, "steps.tsv"), "w") as f:
            for name, rc in self.steps:
                f.write(f"{name}\t{rc}\t3\tcommand of {name}\n")
        return _run([sys.executable, TABLE, self.work] + list(extra))

    def _row(self, what):
        """The text table's line for the row whose label holds `what` (the run must pass)."""
        r = self._table()
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return next(x for x in r.stdout.splitlines() if what in x)

    def test_markdown_has_a_row_with_a_figure_for_every_benchmark_that_ran(self):
        md = os.path.join(self.work, "table.md")
        r = self._table("--markdown", md)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(md) as f:
            text = f.read()
        rows = [line for line in text.splitlines() if line.startswith("| ")][2:]
        # 13 rows in all; the continuous training and the fuzzing did not run here.
        self.assertEqual(len(rows), 11, text)
        self.assertNotIn("NOT MEASURED", text)
        self.assertNotIn("continuous lander", text)
        self.assertNotIn("Fuzzing", text)
        self.assertIn("AMD EPYC 7B13, 2 cores, at commit abc1234+dirty", text)
        self.assertIn("load average (1, 5, 15 min) 1.00 2.00 3.00 before", text)
        self.assertIn("`scripts/headline.sh --short`", text)
        self.assertIn("80/80 episodes identical", text)
        self.assertIn("236.66 vs 234.70 (discrete)", text)
        self.assertIn("×1.20 of the bare RPC's p99 beside the same neighbour", text)
        self.assertIn("1.08× (unary steps)", text)
        self.assertIn("seeds 1, 2, 3: 3/3 solved; median 200k env steps, 20.0 s to solve "
                      "(whole run 60.0 s)", text)
        self.assertIn("deterministic eval (100 ep.) median 262.0, 95% ≥ 200, worst episode "
                      "100.0", text)
        self.assertIn("30k env steps/s = ×0.60 of the RPC floor", text)
        self.assertIn("peak RSS 1,138 MiB at 10,000 live envs", text)
        self.assertIn("sample-gradients/s", text)
        for row in rows:
            self.assertEqual(row.count(" | "), 2, row)
        # The text table printed on stdout has the same figures.
        self.assertIn("80/80 episodes identical", r.stdout)

    def test_markdown_goes_between_the_readmes_markers_and_leaves_the_rest(self):
        readme = os.path.join(self.work, "README.md")
        _write(readme, "# Title\n\nbefore\n<!-- headline:begin -->\nold table\n"
               "<!-- headline:end -->\nafter\n")
        r = self._table("--markdown", readme)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(readme) as f:
            text = f.read()
        self.assertTrue(text.startswith("# Title\n\nbefore\n<!-- headline:begin -->\nMeasured by"))
        self.assertTrue(text.endswith("|\n<!-- headline:end -->\nafter\n"), text)
        self.assertNotIn("old table", text)

    def test_a_benchmark_without_its_figures_fails_and_names_its_log(self):
        os.remove(os.path.join(self.work, "fairness.json"))
        self.steps = [(n, 2 if n == "fairness" else rc) for n, rc in self.steps]
        r = self._table()
        self.assertEqual(r.returncode, 1, r.stdout)
        self.assertIn("NOT MEASURED", r.stdout)
        self.assertIn("`fairness` exited 2", r.stdout)
        self.assertIn("fairness.err", r.stdout)

    def test_a_crash_fails_even_when_the_figures_were_written(self):
        self.steps = [(n, 139 if n == "bench" else rc) for n, rc in self.steps]
        r = self._table()
        self.assertEqual(r.returncode, 1, r.stdout)
        self.assertIn("CRASHED: `bench` exited 139", r.stdout)

    def test_training_reports_unsolved_seeds_and_a_sampled_eval_where_solve_sh_ran_one(self):
        for seed in (1, 2):
            _seed(self.work, "train_continuous", seed, solved=(seed == 1), sampled=True)
        self.steps.append(("train_continuous", 0))
        line = self._row("continuous lander")
        self.assertIn("seeds 1, 2: 1/2 solved", line)
        self.assertIn("sampled eval (100 ep.) median 250.0, 90% ≥ 200", line)
        self.assertIn("deterministic eval (100 ep.) median 261.5", line)

    def test_training_reads_the_per_variant_folders_of_issue_20s_solve_sh(self):
        # solve.sh there writes OUT/discrete/seed-N with eval-sampled.log (at the policy's
        # temperature, which the line names), eval-deterministic.log and, not a log of the kept
        # policy's modes, eval-temperature-1.txt; seed 110 sorts after 102, numerically.
        import shutil
        shutil.rmtree(os.path.join(self.work, "train_fast"))
        for seed in (110, 102):
            d = os.path.join(self.work, "train_fast", "discrete", f"seed-{seed}")
            _seed(os.path.join(self.work, "train_fast"), "discrete", seed, sampled=True)
            os.rename(os.path.join(d, "eval.log"), os.path.join(d, "eval-deterministic.log"))
            _write(os.path.join(d, "eval-sampled.log"),
                   _eval_line(100, "stochastic", 255.0, 97, " (temperature 0.5)"))
            _write(os.path.join(d, "eval-temperature-1.txt"),
                   _eval_line(100, "stochastic", 201.0, 50))
        line = self._row("`fast` preset")
        self.assertIn("seeds 102, 110: 2/2 solved", line)
        self.assertIn("sampled eval (100 ep.) median 255.0, 97% ≥ 200", line)
        self.assertIn("deterministic eval (100 ep.) median 366.0", line)

    def test_fuzzing_counts_the_targets_that_crashed(self):
        # fuzz.sh's own table (printf '%-16s %12s %10s %8s  %s\n'), a crash and a skip among it.
        rows = [("target", "execs", "exec/s", "seconds", "result"),
                ("request_runner", "52000", "1733", "30", "ok"),
                ("checkpoint", "4100", "497", "9", "CRASH (exit 1): ERROR: AddressSanitizer"),
                ("token_file", "-", "-", "-", "not built (skipped)")]
        self._out("fuzz.out", "".join("%-16s %12s %10s %8s  %s\n" % r for r in rows),
                  rc=1, step="fuzz")
        line = self._row("Fuzzing")
        self.assertIn("1 crash; exec/s over about 30 s each: request_runner 1,733/s, "
                      "checkpoint 497/s", line)
        self.assertNotIn("token_file", line)

    def test_a_seed_without_an_evaluation_is_not_measured(self):
        os.remove(os.path.join(self.work, "train_fast", "seed-2", "eval.log"))
        r = self._table()
        self.assertEqual(r.returncode, 1, r.stdout)
        self.assertIn("seed-2: no evaluation", r.stdout)


if __name__ == "__main__":
    unittest.main()
