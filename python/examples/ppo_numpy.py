#!/usr/bin/env python3
# Copyright 2026 The Lunar Lander Service Authors.
"""PPO in plain NumPy through RemoteVectorEnv: the training loop a user writes against a
Gymnasium vector env, with nothing but NumPy (two tanh MLPs, hand-written gradients, Adam).
It shows the loop, not a tuned agent: a few hundred updates improve the return clearly; the
C++ lander-train is the one that solves the task.

    python3 python/examples/ppo_numpy.py --updates 50

SAME_STEP autoreset is used so that a finished env's row already holds the next episode's
first observation and infos["final_obs"] gives the truncated episodes' last observation to
bootstrap from.
"""

import argparse
import time

import numpy as np

import lander_client


class MLP:
    """tanh MLP with an Adam state; forward keeps what backward needs."""

    def __init__(self, sizes, rng, out_scale):
        self.params = []
        for k, (fan_in, fan_out) in enumerate(zip(sizes[:-1], sizes[1:])):
            scale = out_scale if k == len(sizes) - 2 else np.sqrt(2.0)
            w = rng.standard_normal((fan_in, fan_out)) * scale / np.sqrt(fan_in)
            self.params += [w, np.zeros(fan_out)]
        self.m = [np.zeros_like(p) for p in self.params]
        self.v = [np.zeros_like(p) for p in self.params]
        self.t = 0

    def forward(self, x):
        self.acts = [x]
        for k in range(0, len(self.params), 2):
            x = x @ self.params[k] + self.params[k + 1]
            if k < len(self.params) - 2:
                x = np.tanh(x)
            self.acts.append(x)
        return x

    def backward(self, dout):
        grads = [None] * len(self.params)
        for k in range(len(self.params) - 2, -1, -2):
            grads[k] = self.acts[k // 2].T @ dout
            grads[k + 1] = dout.sum(axis=0)
            if k:
                dout = (dout @ self.params[k].T) * (1.0 - self.acts[k // 2] ** 2)
        return grads

    def adam(self, grads, lr, max_norm=0.5, b1=0.9, b2=0.999, eps=1e-8):
        norm = np.sqrt(sum((g * g).sum() for g in grads))
        scale = min(1.0, max_norm / (norm + 1e-12))
        self.t += 1
        for p, g, m, v in zip(self.params, grads, self.m, self.v):
            g = g * scale
            m[:] = b1 * m + (1 - b1) * g
            v[:] = b2 * v + (1 - b2) * g * g
            p -= lr * (m / (1 - b1 ** self.t)) / (np.sqrt(v / (1 - b2 ** self.t)) + eps)


def log_softmax(logits):
    z = logits - logits.max(axis=1, keepdims=True)
    return z - np.log(np.exp(z).sum(axis=1, keepdims=True))


def collect(envs, obs, policy, value, steps, rng, stats):
    """One rollout of `steps` steps on every env."""
    n = envs.num_envs
    buf = {k: [] for k in ("obs", "actions", "logp", "rewards", "dones", "values")}
    for _ in range(steps):
        logp_all = log_softmax(policy.forward(obs))
        probs = np.exp(logp_all)
        actions = (probs.cumsum(axis=1) > rng.random((n, 1))).argmax(axis=1)
        values = value.forward(obs)[:, 0]
        next_obs, rewards, terminated, truncated, infos = envs.step(actions)
        stats["return"] += rewards
        if infos and truncated.any():  # bootstrap truncated episodes from their last obs
            for i in np.flatnonzero(truncated & infos["_final_obs"]):
                rewards[i] += 0.99 * value.forward(infos["final_obs"][i][None])[0, 0]
        for i in np.flatnonzero(terminated | truncated):
            stats["finished"].append(stats["return"][i])
            stats["return"][i] = 0.0
        for key, item in (("obs", obs), ("actions", actions), ("logp", logp_all[np.arange(n), actions]),
                          ("rewards", rewards), ("dones", terminated | truncated),
                          ("values", values)):
            buf[key].append(item)
        obs = next_obs
    return obs, {k: np.array(v) for k, v in buf.items()}


def advantages(buf, last_values, gamma=0.99, lam=0.95):
    steps = len(buf["rewards"])
    adv = np.zeros_like(buf["rewards"])
    last = 0.0
    for t in reversed(range(steps)):
        next_values = last_values if t == steps - 1 else buf["values"][t + 1]
        alive = 1.0 - buf["dones"][t]
        delta = buf["rewards"][t] + gamma * next_values * alive - buf["values"][t]
        last = delta + gamma * lam * alive * last
        adv[t] = last
    return adv, adv + buf["values"]


def update(policy, value, buf, adv, returns, rng, epochs=4, minibatch=256, clip=0.2,
           ent_coef=0.01, lr=3e-4):
    flat = {k: v.reshape(-1, *v.shape[2:]) for k, v in buf.items()}
    adv, returns = adv.reshape(-1), returns.reshape(-1)
    size = adv.size
    for _ in range(epochs):
        order = rng.permutation(size)
        for start in range(0, size, minibatch):
            idx = order[start:start + minibatch]
            b = len(idx)
            a = (adv[idx] - adv[idx].mean()) / (adv[idx].std() + 1e-8)
            logp_all = log_softmax(policy.forward(flat["obs"][idx]))
            probs = np.exp(logp_all)
            ratio = np.exp(logp_all[np.arange(b), flat["actions"][idx]] - flat["logp"][idx])
            unclipped = (ratio * a) <= (np.clip(ratio, 1 - clip, 1 + clip) * a)
            dlogp = np.where(unclipped, -a * ratio, 0.0) / b
            onehot = np.eye(probs.shape[1])[flat["actions"][idx]]
            dlogits = dlogp[:, None] * (onehot - probs)
            entropy = -(probs * logp_all).sum(axis=1)
            dlogits += ent_coef * probs * (logp_all + entropy[:, None]) / b
            policy.adam(policy.backward(dlogits), lr)
            v = value.forward(flat["obs"][idx])[:, 0]
            value.adam(value.backward(((v - returns[idx]) / b)[:, None]), lr)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--address", default=lander_client.DEFAULT_ADDRESS)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=128, help="rollout length per env")
    parser.add_argument("--updates", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    policy = MLP([8, 64, 64, 4], rng, out_scale=0.01)
    value = MLP([8, 64, 64, 1], rng, out_scale=1.0)
    stats = {"return": np.zeros(args.num_envs), "finished": []}
    start = time.perf_counter()
    with lander_client.RemoteVectorEnv(args.num_envs, args.address,
                                       autoreset_mode="SAME_STEP") as envs:
        obs, _ = envs.reset(seed=args.seed)
        for u in range(1, args.updates + 1):
            obs, buf = collect(envs, obs, policy, value, args.steps, rng, stats)
            adv, returns = advantages(buf, value.forward(obs)[:, 0])
            update(policy, value, buf, adv, returns, rng)
            recent = stats["finished"][-100:]
            if u % 5 == 0 or u == args.updates:
                mean = f"{np.mean(recent):8.1f}" if recent else "     n/a"
                steps = u * args.steps * args.num_envs
                print(f"update {u:4d}  env steps {steps:8d}  episodes {len(stats['finished']):5d}"
                      f"  mean return (last 100) {mean}  "
                      f"{steps / (time.perf_counter() - start):7.0f} steps/s", flush=True)


if __name__ == "__main__":
    main()
