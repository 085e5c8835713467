# Copyright 2026 The Lunar Lander Service Authors.
"""By-hand tool (not a test): Stable-Baselines3's PPO with the rl-zoo's LunarLander
hyperparameters, trained through the server (the package's SB3 adapter) or on SB3's
DummyVecEnv over the real Gymnasium LunarLander-v3, then evaluated over sampled and
deterministic test episodes. Issue 20's side-by-side; docs/python.md ("SB3's zoo PPO, side by
side") has the figures it printed.

Needs what no Debian package has: Stable-Baselines3 2.4.1, Gymnasium 1.4.0 and pybox2d,
installed by hand (the developers' recipe), plus Debian's python3-torch, and lander_client
on PYTHONPATH (build/python/lib).

  sb3_side_by_side.py train --env server|gymnasium --seed S [--address HOST:PORT]
      [--steps 1000000] [--out DIR] [--eval-on server,gymnasium] [--episodes 100]
  sb3_side_by_side.py eval --model DIR/model.zip --address HOST:PORT --eval-on ...

Prints one JSON line per (model, eval env) with the sampled and deterministic means, medians,
the fraction >= 200 and the worst episode, and the training wall-clock.
"""

import argparse
import json
import os
import sys
import time

import numpy as np
import torch

# The rl-zoo's hyperparameters for LunarLander-v3 (PPO); everything else is SB3's default.
ZOO = dict(n_steps=1024, batch_size=64, n_epochs=4, gamma=0.999, gae_lambda=0.98,
           ent_coef=0.01)
N_ENVS = 16
EVAL_SEED_BASE = 10**6  # test episodes use seeds no training reset used


def make_train_env(kind, address, seed):
    if kind == "server":
        import lander_client as lc
        return lc.make_sb3_vec_env(N_ENVS, address)
    from stable_baselines3.common.env_util import make_vec_env
    return make_vec_env("LunarLander-v3", n_envs=N_ENVS, seed=seed)


def make_eval_env(kind, address):
    if kind == "server":
        import lander_client as lc
        return lc.RemoteEnv(address)
    import gymnasium
    return gymnasium.make("LunarLander-v3")


def evaluate(model, kind, address, episodes, deterministic):
    """Returns of `episodes` test episodes (seeds EVAL_SEED_BASE + i) of `model`."""
    env = make_eval_env(kind, address)
    torch.manual_seed(12345)  # sampled actions draw from torch's generator
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED_BASE + i)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=deterministic)
            obs, reward, terminated, truncated, _ = env.step(int(action))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    env.close()
    return np.array(returns)


def summary(returns):
    return dict(mean=round(float(returns.mean()), 2), median=round(float(np.median(returns)), 2),
                ge200=int((returns >= 200).sum()), min=round(float(returns.min()), 2))


def report(model, args, train_env, wall):
    for kind in args.eval_on.split(","):
        row = dict(trained_on=train_env, seed=args.seed, eval_on=kind,
                   steps=int(model.num_timesteps), train_wall_s=wall,
                   threads=torch.get_num_threads(), load=os.getloadavg()[0])
        for mode, det in (("sampled", False), ("deterministic", True)):
            t = time.monotonic()
            row[mode] = summary(evaluate(model, kind, args.address, args.episodes, det))
            row[mode + "_eval_s"] = round(time.monotonic() - t, 1)
        print(json.dumps(row), flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("command", choices=("train", "eval"))
    p.add_argument("--env", choices=("server", "gymnasium"), default="server")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--address", default="127.0.0.1:50051")
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--eval-on", default=None, help="comma-separated: server,gymnasium")
    p.add_argument("--out", default=None, help="directory for model.zip")
    p.add_argument("--model", default=None, help="eval: a model.zip saved by train")
    args = p.parse_args()
    torch.set_num_threads(1)
    from stable_baselines3 import PPO

    if args.command == "eval":
        model = PPO.load(args.model, device="cpu")
        args.eval_on = args.eval_on or "server,gymnasium"
        report(model, args, "?", None)
        return
    args.eval_on = args.eval_on or args.env
    venv = make_train_env(args.env, args.address, args.seed)
    model = PPO("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0, **ZOO)
    t = time.monotonic()
    model.learn(total_timesteps=args.steps)
    wall = round(time.monotonic() - t, 1)
    venv.close()
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        model.save(os.path.join(args.out, "model.zip"))
    report(model, args, args.env, wall)


if __name__ == "__main__":
    sys.exit(main())
