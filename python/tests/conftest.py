import pathlib

import pytest

DATA = pathlib.Path(__file__).parent / "data"
SCRIPT = DATA / "envs.reach"

# (env name, rewards block): one env of each kind the issue names
KINDS = [
    ("grid", None),
    ("point", None),
    ("road", "traffic_rules_same"),
    ("turtle", "turtle_shaping"),
    ("door_key", "minigrid"),
]


@pytest.fixture
def script():
    return str(SCRIPT)
