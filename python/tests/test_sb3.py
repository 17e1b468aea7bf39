"""SB3 trains on reach: DQN with HerReplayBuffer on a small reach maze.

The maze is `u` of tests/data/envs.reach (7 x 5 tiles, a U-turn corridor of
10 free tiles), start and goal each drawn uniformly over the free tiles,
30 steps an episode, std::rewards::sparse. DQN (SB3 defaults but for the
numbers below) with HER (`future`, 4 relabelled goals a transition), 6,000
env steps. The success rate is measured over 100 greedy test episodes on
seeds the training never saw; a random policy reaches the goal in ~35% of
them (measured below, in the same test), so the bar is set well above it.
"""

import numpy as np
import pytest

import torch  # noqa: E402
from stable_baselines3 import DQN, HerReplayBuffer  # noqa: E402

import reach  # noqa: E402
from conftest import SCRIPT  # noqa: E402

BUDGET = 6_000
EPISODES = 100
SUCCESS_BAR = 0.9


def success_rate(env, act, seeds):
    reached = 0
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        for _ in range(30):
            obs, _, term, trunc, info = env.step(act(obs))
            if term:
                reached += int(info["is_success"])
                break
            if trunc:
                break
    return reached / len(seeds)


def test_dqn_with_her_learns_a_small_maze():
    torch.manual_seed(0)
    torch.set_num_threads(1)
    env = reach.make(SCRIPT, "small", seed=0)
    model = DQN(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"),
        learning_starts=300,
        learning_rate=1e-3,
        buffer_size=BUDGET,
        batch_size=64,
        gamma=0.9,
        train_freq=1,
        gradient_steps=1,
        target_update_interval=200,
        exploration_fraction=0.5,
        exploration_final_eps=0.05,
        policy_kwargs=dict(net_arch=[64, 64]),
        seed=0,
        verbose=0,
    )
    model.learn(total_timesteps=BUDGET)
    test = reach.make(SCRIPT, "small")
    seeds = np.arange(10_000, 10_000 + EPISODES)
    rng = np.random.default_rng(0)
    random_rate = success_rate(test, lambda _: int(rng.integers(4)), seeds)
    trained_rate = success_rate(test, lambda o: int(model.predict(o, deterministic=True)[0]), seeds)
    print(f"success over {EPISODES} test episodes after {BUDGET} steps: trained {trained_rate:.2f}, random {random_rate:.2f}")
    assert trained_rate >= SUCCESS_BAR, (trained_rate, random_rate)
    assert trained_rate > random_rate + 0.3
