#!/usr/bin/env python3
# Copyright 2026 The Lunar Lander Service Authors.
"""Gymnasium's heuristic controller flying a vector of remote landers, one episode per seed
(as `lander-sim heuristic` runs it in-process; the same seeds give the same returns).

    python3 python/examples/heuristic_agent.py --num-envs 16 --episodes 64
"""

import argparse

import numpy as np

import lander_client


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--address", default=lander_client.DEFAULT_ADDRESS)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--first-seed", type=int, default=1000)
    parser.add_argument("--continuous", action="store_true")
    args = parser.parse_args()

    policy = (lander_client.heuristic_continuous_actions if args.continuous else
              lander_client.heuristic_actions)
    n = min(args.num_envs, args.episodes)
    returns = []
    # DISABLED autoreset: each finished env is reset explicitly with the next seed.
    with lander_client.RemoteVectorEnv(n, args.address, continuous=args.continuous,
                                       autoreset_mode="DISABLED") as envs:
        next_seed = args.first_seed + n
        obs, _ = envs.reset(seed=args.first_seed)
        totals = np.zeros(n)
        active = np.ones(n, bool)
        while active.any():
            # Envs whose episodes are all played keep flying (their results are ignored).
            obs, rewards, terminated, truncated, _ = envs.step(policy(obs))
            totals += rewards
            finished = terminated | truncated
            if finished.any():
                done = finished & active
                returns.extend(totals[done])
                totals[finished] = 0.0
                seeds = np.zeros(n, np.uint64)  # only the masked envs' seeds are used
                for i in np.flatnonzero(done):
                    if next_seed < args.first_seed + args.episodes:
                        seeds[i] = next_seed
                        next_seed += 1
                    else:
                        active[i] = False
                obs, _ = envs.reset(seed=list(seeds), options={"reset_mask": finished})
    returns = np.array(returns[:args.episodes])
    print(f"heuristic {'continuous' if args.continuous else 'discrete'}: {len(returns)} "
          f"episodes, mean return {returns.mean():.2f} (std {returns.std():.2f}), "
          f"{(returns >= 200).mean():.0%} at or above 200")


if __name__ == "__main__":
    main()
