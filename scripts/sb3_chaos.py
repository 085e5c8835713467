# Copyright 2026 The Lunar Lander Service Authors.
"""By-hand tool (not a test): issue 17's SB3 chaos run. Stable-Baselines3's PPO (the
rl-zoo's LunarLander hyperparameters, 16 envs through the package's SB3 adapter) learns
against 3 local lander-server replicas while a loop kills (-9) or SIGTERMs a random replica
and restarts it every 2-5 s; then the same seed learns again with no faults. It checks that
learn() finished, prints the faults and the adapter's stats, and compares the two runs
rollout by rollout (observations, actions, rewards, episode starts, values, log-probs) and
the final policy parameters, all exactly. docs/reliability.md has the figures it printed.

Needs Stable-Baselines3 2.4.1 installed by hand (the developers' recipe) and Debian's
python3-torch; lander_client on PYTHONPATH (build/python/lib); LANDER_SERVER_BINARY (the
lander-server to run). Uses the Python tests' replica and chaos support (python/tests).

  sb3_chaos.py [--steps 100000] [--seed 0] [--chaos-seed 17] [--min-faults 10]
"""

import argparse
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python",
                                "tests"))
from lander_test_server import Replica, address_list  # noqa: E402
from test_chaos import FLAGS, Chaos  # noqa: E402

import lander_client as lc  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

ZOO = dict(n_steps=1024, batch_size=64, n_epochs=4, gamma=0.999, gae_lambda=0.98,
           ent_coef=0.01)
BUFFER_FIELDS = ("observations", "actions", "rewards", "episode_starts", "values",
                 "log_probs")


class RecordRollouts(BaseCallback):
    """Keeps a copy of every rollout buffer as it stands when the rollout ends."""

    def __init__(self):
        super().__init__()
        self.rollouts = []

    def _on_step(self):
        return True

    def _on_rollout_end(self):
        buf = self.model.rollout_buffer
        self.rollouts.append({f: np.copy(getattr(buf, f)) for f in BUFFER_FIELDS})


def learn(address, args):
    venv = lc.make_sb3_vec_env(16, address, client_id="sb3-chaos")
    model = PPO("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0, **ZOO)
    recorder = RecordRollouts()
    began = time.monotonic()
    model.learn(total_timesteps=args.steps, callback=recorder)
    wall = time.monotonic() - began
    stats = venv.stats
    venv.close()
    return model, recorder.rollouts, stats, wall


def compare(chaos_run, calm_run):
    """Differences between the two runs' rollouts and parameters (empty: identical)."""
    diffs = []
    (model_a, rollouts_a), (model_b, rollouts_b) = chaos_run, calm_run
    if len(rollouts_a) != len(rollouts_b):
        diffs.append(f"rollouts: {len(rollouts_a)} vs {len(rollouts_b)}")
    for k, (a, b) in enumerate(zip(rollouts_a, rollouts_b)):
        for f in BUFFER_FIELDS:
            if not np.array_equal(a[f], b[f]):
                step = int(np.argwhere(a[f] != b[f])[0][0])
                diffs.append(f"rollout {k}: {f} differs first at step {step}")
    params_a, params_b = model_a.policy.state_dict(), model_b.policy.state_dict()
    for name in params_b:
        if not torch.equal(params_a[name], params_b[name]):
            diffs.append(f"parameter {name} differs")
    return diffs


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--chaos-seed", type=int, default=17)
    p.add_argument("--min-faults", type=int, default=10)
    args = p.parse_args()
    torch.set_num_threads(1)
    # The undisturbed run first, on replicas of its own: a replica the chaos thread restarted
    # dies with that thread (the test support's PR_SET_PDEATHSIG), so none is reused.
    replicas = [Replica(*FLAGS) for _ in range(3)]
    try:
        calm_model, calm_rollouts, calm_stats, calm_wall = learn(address_list(replicas), args)
    finally:
        for replica in replicas:
            replica.stop()
    print(f"sb3_chaos: undisturbed run: {calm_model.num_timesteps} timesteps in "
          f"{calm_wall:.1f} s; {calm_stats}", flush=True)
    replicas = [Replica(*FLAGS) for _ in range(3)]
    try:
        chaos = Chaos(replicas, seed=args.chaos_seed)
        try:
            model, rollouts, stats, wall = learn(address_list(replicas), args)
        finally:
            chaos.stop()
    finally:
        for replica in replicas:
            replica.stop()
    kinds = [kind.split(" (")[0] for kind, _ in chaos.faults]
    print(f"sb3_chaos: learn() finished under chaos: {model.num_timesteps} timesteps in "
          f"{wall:.1f} s; faults={len(chaos.faults)} (kill -9: {kinds.count('kill -9')}, "
          f"SIGTERM: {kinds.count('SIGTERM')}); {stats}", flush=True)
    diffs = compare((model, rollouts), (calm_model, calm_rollouts))
    for line in diffs[:20]:
        print("sb3_chaos: DIFFERENT:", line)
    if not diffs:
        print(f"sb3_chaos: IDENTICAL: {len(rollouts)} rollouts ({', '.join(BUFFER_FIELDS)}) "
              f"and all {len(model.policy.state_dict())} policy tensors equal")
    failed = diffs or chaos.error or len(chaos.faults) < args.min_faults
    if chaos.error:
        print("sb3_chaos: chaos loop failed:", repr(chaos.error))
    if len(chaos.faults) < args.min_faults:
        print(f"sb3_chaos: only {len(chaos.faults)} faults (< {args.min_faults})")
    print("sb3_chaos:", "FAILED" if failed else "PASSED")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
