#!/usr/bin/env python3
# Copyright 2026 The Lunar Lander Service Authors.
"""A random agent on one remote LunarLander-v3: the smallest complete use of lander_client.

    lander-server &                      # listens on 127.0.0.1:50051
    python3 python/examples/random_agent.py --episodes 3
"""

import argparse

import lander_client


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--address", default=lander_client.DEFAULT_ADDRESS)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    with lander_client.make("LunarLander-v3", address=args.address) as env:
        env.action_space.seed(args.seed)
        for episode in range(args.episodes):
            obs, info = env.reset(seed=args.seed + episode)
            total, steps, done = 0.0, 0, False
            while not done:
                obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
                total += reward
                steps += 1
                done = terminated or truncated
            print(f"episode {episode + 1}: return {total:8.2f} in {steps} steps "
                  f"({'landed or crashed' if terminated else 'time limit'})")


if __name__ == "__main__":
    main()
