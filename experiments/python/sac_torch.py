#!/usr/bin/env python3
"""A compact SAC in PyTorch (Debian's python3-torch) on socnav.VectorEnv, for a given number of
minutes, writing a learning curve (curve.csv, and curve.png when matplotlib is there).

  /usr/bin/python3 experiments/python/sac_torch.py --minutes 30 --out runs/sac-torch

The world is the C++ trainer's (configs/train/quick.yaml: its scenes, crowd and rewards; no
global replanning there either), the observation the 26-float vector only (an MLP; the C++
trainer's default `rays` encoder also reads the ego maps), SAC as in learner/sac.h: twin
critics with Polyak targets, tanh-squashed Gaussian actor, automatic entropy tuning to -2,
time-limit truncations bootstrap from infos["final_obs"]. Every --eval-minutes the mean action
is scored on a fixed set of validation episodes (val split, 3 cooperative pedestrians, seed
1000; one episode per slot, all counted): the curve's success rate (sr) column.
"""
import argparse
import csv
import os
import sys
import time

import numpy as np

import socnav  # first: it makes OpenMP threads sleep rather than spin (see socnav/__init__.py)
import torch
import torch.nn as nn
import torch.nn.functional as F

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def mlp(inputs, outputs, hidden):
    layers, width = [], inputs
    for h in hidden:
        layers += [nn.Linear(width, h), nn.ReLU()]
        width = h
    return nn.Sequential(*layers, nn.Linear(width, outputs))


class Actor(nn.Module):
    def __init__(self, obs_dim, hidden):
        super().__init__()
        self.net = mlp(obs_dim, 4, hidden)

    def forward(self, obs, deterministic=False):
        mean, log_std = self.net(obs).chunk(2, dim=-1)
        log_std = log_std.clamp(-20, 2)
        if deterministic:
            return torch.tanh(mean), None
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        a = torch.tanh(u)
        # log pi(a) of the squashed Gaussian.
        logp = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * np.log(2 * np.pi)).sum(-1)
        logp -= (2 * (np.log(2) - u - F.softplus(-2 * u))).sum(-1)
        return a, logp


class Critic(nn.Module):
    def __init__(self, obs_dim, hidden):
        super().__init__()
        self.q1, self.q2 = mlp(obs_dim + 2, 1, hidden), mlp(obs_dim + 2, 1, hidden)

    def forward(self, obs, act):
        x = torch.cat([obs, act], -1)
        return self.q1(x).squeeze(-1), self.q2(x).squeeze(-1)


class Replay:
    def __init__(self, capacity, obs_dim):
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.act = np.zeros((capacity, 2), np.float32)
        self.rew = np.zeros(capacity, np.float32)
        self.term = np.zeros(capacity, np.float32)
        self.capacity, self.size, self.pos = capacity, 0, 0

    def add(self, obs, act, rew, term, next_obs):
        n = len(obs)
        idx = (self.pos + np.arange(n)) % self.capacity
        self.obs[idx], self.act[idx], self.rew[idx] = obs, act, rew
        self.term[idx], self.next_obs[idx] = term, next_obs
        self.pos = (self.pos + n) % self.capacity
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch, rng):
        i = rng.integers(0, self.size, batch)
        return tuple(torch.from_numpy(x[i]) for x in
                     (self.obs, self.act, self.rew, self.term, self.next_obs))


class Sac:
    def __init__(self, obs_dim, a):
        self.actor = Actor(obs_dim, a.hidden)
        self.critic = Critic(obs_dim, a.hidden)
        self.target = Critic(obs_dim, a.hidden)
        self.target.load_state_dict(self.critic.state_dict())
        self.log_alpha = torch.zeros((), requires_grad=True)
        self.opt_actor = torch.optim.Adam(self.actor.parameters(), lr=a.lr)
        self.opt_critic = torch.optim.Adam(self.critic.parameters(), lr=a.lr)
        self.opt_alpha = torch.optim.Adam([self.log_alpha], lr=a.lr)
        self.gamma, self.tau, self.target_entropy = a.gamma, a.tau, -2.0

    @torch.no_grad()
    def act(self, obs, deterministic=False):
        a, _ = self.actor(torch.tensor(obs), deterministic)  # a copy: obs may be a read-only view
        return a.numpy()

    def update(self, obs, act, rew, term, next_obs):
        alpha = self.log_alpha.exp().detach()
        with torch.no_grad():
            next_a, next_logp = self.actor(next_obs)
            q1t, q2t = self.target(next_obs, next_a)
            y = rew + self.gamma * (1 - term) * (torch.min(q1t, q2t) - alpha * next_logp)
        q1, q2 = self.critic(obs, act)
        critic_loss = F.mse_loss(q1, y) + F.mse_loss(q2, y)
        self.opt_critic.zero_grad()
        critic_loss.backward()
        self.opt_critic.step()
        a, logp = self.actor(obs)
        q1p, q2p = self.critic(obs, a)
        actor_loss = (alpha * logp - torch.min(q1p, q2p)).mean()
        self.opt_actor.zero_grad()
        actor_loss.backward()
        self.opt_actor.step()
        alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
        self.opt_alpha.zero_grad()
        alpha_loss.backward()
        self.opt_alpha.step()
        with torch.no_grad():
            for p, tp in zip(self.critic.parameters(), self.target.parameters()):
                tp.mul_(1 - self.tau).add_(self.tau * p)
        return float(critic_loss), float(alpha)


def validate(agent, a):
    """Success rate of the mean action on a fixed set of validation episodes (val split, 3
    cooperative pedestrians, seed 1000): the first episode of each of --val-episodes slots, every
    one counted. (Counting the first N episodes to end in fewer slots favours the short ones.)"""
    overrides = {"env.split": "val", "env.seed": 1000, "crowd.peds_min": 3, "crowd.peds_max": 3,
                 "crowd.mode": "coop"}
    ended = np.zeros(a.val_episodes, dtype=bool)
    success = 0
    with socnav.VectorEnv(a.config, num_envs=a.val_episodes, threads=a.env_threads,
                          overrides=overrides, autoreset_mode="disabled") as env:
        obs, _ = env.reset(seed=1000)
        while not ended.all():
            obs, _, _, _, infos = env.step(agent.act(obs["vector"], deterministic=True))
            if infos and "_final_info" in infos:
                m = infos["_final_info"] & ~ended
                success += int(infos["final_info"]["success"][m].sum())
                ended |= m
    return 100.0 * success / a.val_episodes


def plot(rows, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    t = [r["minutes"] for r in rows]
    ax[0].plot(t, [r["sr"] for r in rows], "o-", label="validation SR (mean action)")
    ax[0].plot(t, [r["train_sr"] for r in rows], ".-", alpha=0.6, label="training episodes SR")
    ax[0].set_xlabel("minutes")
    ax[0].set_ylabel("success rate %")
    ax[0].legend()
    ax[1].plot([r["env_steps"] for r in rows], [r["sr"] for r in rows], "o-")
    ax[1].set_xlabel("env steps")
    ax[1].set_ylabel("validation SR %")
    fig.suptitle("sac_torch.py on socnav.VectorEnv")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return True


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=30)
    p.add_argument("--out", default="runs/sac-torch")
    p.add_argument("--config", default=os.path.join(ROOT, "configs", "train", "quick.yaml"))
    p.add_argument("--num-envs", type=int, default=32)
    p.add_argument("--env-threads", type=int, default=1)
    p.add_argument("--torch-threads", type=int, default=1)
    p.add_argument("--updates-per-step", type=float, default=0.02,
                   help="gradient updates per env step (the C++ preset's train.updates_per_step)")
    p.add_argument("--warmup", type=int, default=10000, help="env steps of random actions")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--hidden", type=int, nargs="+", default=[256, 256])
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--tau", type=float, default=0.005)
    p.add_argument("--replay", type=int, default=1_000_000)
    p.add_argument("--eval-minutes", type=float, default=5)
    p.add_argument("--val-episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    torch.set_num_threads(a.torch_threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    os.makedirs(a.out, exist_ok=True)

    env = socnav.VectorEnv(a.config, num_envs=a.num_envs, threads=a.env_threads)
    dim = env.single_observation_space["vector"].shape[0]
    agent, replay = Sac(dim, a), Replay(a.replay, dim)
    obs, _ = env.reset(seed=a.seed)
    obs = obs["vector"].copy()
    start = time.monotonic()
    next_eval, steps, updates, owed = 0.0, 0, 0, 0.0
    window, returns = [], np.zeros(a.num_envs)
    rows, fields = [], ["minutes", "env_steps", "updates", "episodes", "sr", "train_sr",
                        "train_collision", "train_return", "critic_loss", "alpha"]
    losses = (float("nan"), float("nan"))
    episodes = 0
    with open(os.path.join(a.out, "curve.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        while True:
            minutes = (time.monotonic() - start) / 60
            if minutes >= next_eval or minutes >= a.minutes:
                recent = window[-200:]
                row = {"minutes": round(minutes, 3), "env_steps": steps, "updates": updates,
                       "episodes": episodes, "sr": validate(agent, a),
                       "train_sr": 100 * np.mean([w[0] for w in recent]) if recent else 0.0,
                       "train_collision": 100 * np.mean([w[1] for w in recent]) if recent else 0,
                       "train_return": np.mean([w[2] for w in recent]) if recent else 0.0,
                       "critic_loss": losses[0], "alpha": losses[1]}
                rows.append(row)
                writer.writerow(row)
                f.flush()
                print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                               for k, v in row.items()), file=sys.stderr, flush=True)
                next_eval += a.eval_minutes
                if minutes >= a.minutes:
                    break
            if steps < a.warmup:
                act = rng.uniform(-1, 1, (a.num_envs, 2)).astype(np.float32)
            else:
                act = agent.act(obs)
            nobs, rew, term, trunc, infos = env.step(act)
            nobs = nobs["vector"]
            target = nobs.copy()
            returns += rew
            if infos:
                ended = infos["_final_obs"]
                target[ended] = infos["final_obs"]["vector"][ended]  # bootstrap from the last
                fi = infos["final_info"]
                for e in np.flatnonzero(ended):
                    window.append((bool(fi["success"][e]), bool(fi["collision"][e]), returns[e]))
                    returns[e] = 0
                episodes += int(ended.sum())
                window = window[-1000:]
            replay.add(obs, act, rew, term.astype(np.float32), target)
            obs = nobs.copy()
            steps += a.num_envs
            if steps >= a.warmup:
                owed += a.updates_per_step * a.num_envs
                while owed >= 1:
                    losses = agent.update(*replay.sample(a.batch, rng))
                    updates += 1
                    owed -= 1
    env.close()
    torch.save(agent.actor.state_dict(), os.path.join(a.out, "actor.pt"))
    if plot(rows, os.path.join(a.out, "curve.png")):
        print(f"sac_torch: wrote {a.out}/curve.csv, curve.png", file=sys.stderr)
    else:
        print(f"sac_torch: wrote {a.out}/curve.csv (no matplotlib: no PNG)", file=sys.stderr)


if __name__ == "__main__":
    main()
