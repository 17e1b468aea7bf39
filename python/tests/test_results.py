"""reach.run and reach.read_results: the CLI's tables as data frames."""

import textwrap

import numpy as np
import pytest

import reach

RUN = textwrap.dedent(
    """\
    use std::agents::{random_agent}

    maze u {
      map: \"\"\"
        #######
        #S....#
        #####.#
        #G....#
        #######
      \"\"\"
    }

    env small = grid_maze(u) { start: uniform_free  goals: uniform_free  max_steps: 30 }

    experiment tiny {
      env: small
      agents: [random_agent]
      seeds: [0, 1]
      budget: 2000 steps
      every 500 steps: evaluate accuracy(goals: 5)
      output: "out"
    }
    """
)


@pytest.fixture
def experiment(tmp_path):
    path = tmp_path / "tiny.reach"
    path.write_text(RUN)
    return path


def test_run_returns_the_metrics_table_and_writes_the_results(experiment, tmp_path):
    import pandas as pd
    frame = reach.run(experiment)
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == ["experiment", "env", "agent", "seed", "step", "metric", "value"]
    assert set(frame["seed"]) == {0, 1}
    acc = frame[frame["metric"] == "accuracy"]
    assert len(acc) >= 2 * 4 and acc["value"].between(0, 1).all()
    # written where `output:` says, and read back the same
    again = reach.read_results(tmp_path / "out")
    pd.testing.assert_frame_equal(frame, again)
    with open(tmp_path / "out" / "metrics.csv") as f:
        assert f.readline().startswith("experiment,env,agent,seed")
    # one seed fixes everything
    frame2 = reach.run(experiment, out=tmp_path / "again")
    pd.testing.assert_frame_equal(frame, frame2)


def test_without_pandas_a_dict_of_arrays(experiment, tmp_path):
    table = reach.run(experiment, seeds=[3], as_frame=False)
    assert isinstance(table, dict)
    assert table["seed"].dtype == np.int64 and set(table["seed"]) == {3}
    assert table["value"].dtype == np.float64
    assert table["metric"].dtype == object
    episodes = reach.read_results(tmp_path / "out", "episodes", as_frame=False)
    assert episodes["reached"].dtype == bool
    assert episodes["length"].dtype == np.int64 and (episodes["length"] > 0).all()


def test_a_missing_results_directory(tmp_path):
    with pytest.raises(reach.CheckError, match="metrics.csv"):
        reach.read_results(tmp_path / "none")


def test_an_unknown_experiment(experiment):
    with pytest.raises(reach.CheckError, match="E0804"):
        reach.run(experiment, "huge")
