"""Record MiniGrid's egocentric observations on a fixed DoorKey-8x8 layout
over 200 random actions, for tests/minigrid.rs to compare reach against.

    python tests/data/minigrid/doorkey_trace.py > tests/data/minigrid/doorkey_trace.txt

Needs `pip install minigrid` (.ci/run does it in target/minigrid-venv and
checks that the committed trace is what MiniGrid writes). The layout:

    ########
    #>.#...#      agent at (1, 1) facing east
    #.K#...#      yellow key at (2, 2)
    #..D...#      locked yellow door at (3, 3)
    #..#...#
    #..#...#
    #..#..G#      goal at (6, 6)
    ########

Each line after the header: the action taken (-1 for the observation after
a reset), the agent's x, y and direction, whether the step terminated the
episode, then the 7 x 7 x 3 image flattened in numpy's order ([x][y][k]).
The episode is reset (to the same layout) when it terminates.
"""

import numpy as np
from minigrid.core.grid import Grid
from minigrid.core.mission import MissionSpace
from minigrid.core.world_object import Door, Goal, Key
from minigrid.minigrid_env import MiniGridEnv


class FixedDoorKey(MiniGridEnv):
    def __init__(self):
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "fixed"),
            width=8,
            height=8,
            max_steps=640,
            see_through_walls=False,
            agent_view_size=7,
        )

    def _gen_grid(self, width, height):
        self.grid = Grid(width, height)
        self.grid.wall_rect(0, 0, width, height)
        self.grid.vert_wall(3, 0)
        self.put_obj(Door("yellow", is_locked=True), 3, 3)
        self.put_obj(Key("yellow"), 2, 2)
        self.put_obj(Goal(), 6, 6)
        self.agent_pos = (1, 1)
        self.agent_dir = 0
        self.mission = "fixed"


def line(action, env, obs, terminated):
    x, y = env.agent_pos
    image = " ".join(str(int(v)) for v in obs["image"].flatten())
    return f"{action} {x} {y} {env.agent_dir} {int(terminated)} {image}"


def main():
    env = FixedDoorKey()
    obs, _ = env.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 7, 200)
    print("# minigrid fixed DoorKey-8x8: action x y dir terminated image[147]")
    print(line(-1, env, obs, False))
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(int(a))
        print(line(int(a), env, obs, terminated))
        if terminated or truncated:
            obs, _ = env.reset(seed=0)
            print(line(-1, env, obs, False))


if __name__ == "__main__":
    main()
