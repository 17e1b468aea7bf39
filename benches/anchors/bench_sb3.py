"""Stable-Baselines3 anchors for reach's `cargo bench --bench train`: env steps per second of flat
training on the 41 x 41 four-rooms grid maze (read from stdlib/mazes.reach), written as a plain
Python gymnasium env: 4 moves, observation = (x, y, goal x, goal y), goals uniform over free
tiles, -1 a step, episodes of at most 100 steps, as benches/train.rs runs reach. One process on one
core (torch.set_num_threads(1)); the median of --runs runs.
- DQN: net [64, 64], batch 100, buffer 100k, a gradient step every env step (train_freq 1,
  gradient_steps 1), learning_starts 1,000; timed over --dqn-steps steps after those.
- PPO: net [64, 64] tanh, n_steps 2048, batch 64, 10 epochs; timed over 3 rollouts + updates.
    python3 -m venv target/anchors-sb3 && target/anchors-sb3/bin/pip install stable-baselines3 gymnasium
usage: bench_sb3.py [--runs 3] [--dqn-steps 5000]"""
import argparse, os, re, statistics, time

ap = argparse.ArgumentParser()
ap.add_argument("--runs", type=int, default=3)
ap.add_argument("--dqn-steps", type=int, default=5000)
args = ap.parse_args()

import numpy as np, torch, gymnasium as gym  # noqa: E402
from stable_baselines3 import DQN, PPO  # noqa: E402
torch.set_num_threads(1)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
src = open(os.path.join(ROOT, "stdlib", "mazes.reach")).read()
rows = re.search(r'maze four_rooms \{\s*map: """\n(.*?)"""', src, re.S).group(1).split("\n")
rows = [r.strip() for r in rows if r.strip()]
FREE = [(x, y) for y, r in enumerate(rows) for x, c in enumerate(r) if c != "#"]
START = next((x, y) for y, r in enumerate(rows) for x, c in enumerate(r) if c == "S")
MOVES = [(0, -1), (0, 1), (1, 0), (-1, 0)]

class FourRooms(gym.Env):
    observation_space = gym.spaces.Box(-100, 100, (4,), np.float32)
    action_space = gym.spaces.Discrete(4)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.pos, self.t = START, 0
        self.goal = FREE[self.np_random.integers(len(FREE))]
        return self.obs(), {}

    def obs(self):
        return np.array([*self.pos, *self.goal], np.float32)

    def step(self, a):
        dx, dy = MOVES[int(a)]
        x, y = self.pos[0] + dx, self.pos[1] + dy
        if rows[y][x] != "#":
            self.pos = (x, y)
        self.t += 1
        done = self.pos == self.goal
        return self.obs(), (0.0 if done else -1.0), done, self.t >= 100, {}

def dqn_rate():
    m = DQN("MlpPolicy", FourRooms(), policy_kwargs=dict(net_arch=[64, 64]), batch_size=100,
            buffer_size=100_000, train_freq=1, gradient_steps=1, learning_starts=1000, seed=0, device="cpu")
    m.learn(1000)
    t = time.perf_counter()
    m.learn(args.dqn_steps, reset_num_timesteps=False)
    return args.dqn_steps / (time.perf_counter() - t)

def ppo_rate():
    m = PPO("MlpPolicy", FourRooms(), policy_kwargs=dict(net_arch=[64, 64], activation_fn=torch.nn.Tanh),
            n_steps=2048, batch_size=64, n_epochs=10, seed=0, device="cpu")
    t = time.perf_counter()
    m.learn(3 * 2048)
    return 3 * 2048 / (time.perf_counter() - t)

import stable_baselines3  # noqa: E402
print(f"stable-baselines3 {stable_baselines3.__version__} torch {torch.__version__} threads 1")
print(f"sb3_dqn_steps_per_s {statistics.median(dqn_rate() for _ in range(args.runs)):.0f}")
print(f"sb3_ppo_steps_per_s {statistics.median(ppo_rate() for _ in range(args.runs)):.0f}")
