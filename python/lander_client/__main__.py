# Copyright 2026 The Lunar Lander Service Authors.
"""`python -m lander_client`: a smoke test of an installed package against a server. Flies
Gymnasium's heuristic controller for a few episodes on one RemoteEnv and prints each return.

    python -m lander_client --address 127.0.0.1:50051 --episodes 3
"""

import argparse
import sys

import lander_client


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lander_client",
                                     description=__doc__.splitlines()[1].strip())
    parser.add_argument("--address", default=lander_client.DEFAULT_ADDRESS)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="episode i gets seed + i")
    parser.add_argument("--continuous", action="store_true")
    args = parser.parse_args(argv)
    policy = (lander_client.heuristic_continuous_actions if args.continuous else
              lander_client.heuristic_actions)
    with lander_client.RemoteEnv(args.address, continuous=args.continuous) as env:
        for episode in range(args.episodes):
            obs, _ = env.reset(seed=args.seed + episode)
            total, steps, done = 0.0, 0, False
            while not done:
                obs, reward, terminated, truncated, _ = env.step(policy(obs))
                total, steps, done = total + reward, steps + 1, terminated or truncated
            print(f"episode {episode + 1}: return {total:.2f} in {steps} steps")
    print(f"lander_client {lander_client.__version__}: {args.episodes} episodes on {args.address}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
