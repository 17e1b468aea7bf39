"""Bad input: a clear error, never a crash of the interpreter."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import reach
from conftest import SCRIPT

BROKEN = textwrap.dedent(
    """\
    maze m {
      map: \"\"\"
        ####
        #S.#
        ####
      \"\"\"
    }
    env e = grid_maze(m) { max_stepz: 10 }
    """
)


def test_a_bad_script_raises_check_error_with_the_rendered_diagnostic(tmp_path):
    bad = tmp_path / "bad.reach"
    bad.write_text(BROKEN)
    with pytest.raises(reach.CheckError) as caught:
        reach.check(bad)
    e = caught.value
    text = str(e)
    # rendered as reach check prints it: code, file:line:col, the span underlined
    assert "error[E" in text and f"{bad}:8:" in text and "^" in text
    assert "max_stepz" in text
    assert e.diagnostics, "the diagnostics list"
    d = e.diagnostics[0]
    assert d.severity == "error" and d.code.startswith("E")
    assert d.file == str(bad) and d.line == 8 and d.column > 1
    assert "max_stepz" in d.rendered
    # make and make_vec say the same
    with pytest.raises(reach.CheckError, match="max_stepz"):
        reach.make(bad, "e")
    with pytest.raises(reach.CheckError, match="max_stepz"):
        reach.make_vec(bad, "e", 4)
    assert issubclass(reach.CheckError, reach.ReachError)


def test_a_missing_file_is_a_check_error(tmp_path):
    with pytest.raises(reach.CheckError, match="E0801"):
        reach.check(tmp_path / "nothing.reach")


def test_an_unknown_env_or_rewards_names_what_there_is():
    with pytest.raises(reach.CheckError, match="E1301") as caught:
        reach.make(SCRIPT, "gird")
    assert "did you mean `grid`" in str(caught.value) or "grid" in caught.value.diagnostics[0].help
    with pytest.raises(reach.CheckError, match="no rewards block named `nope`"):
        reach.make(SCRIPT, "grid", rewards="nope")
    # a goal-less default: the road env needs rewards
    with pytest.raises(reach.CheckError, match="E0411"):
        reach.make(SCRIPT, "road")


def test_an_action_outside_the_space_raises_value_error_naming_it():
    env = reach.make(SCRIPT, "grid")
    env.reset(seed=0)
    for bad in (4, -1, 10**30, 1.5, "up", None):
        with pytest.raises(ValueError, match=r"Discrete\(4\)"):
            env.step(bad)
    point = reach.make(SCRIPT, "point")
    point.reset(seed=0)
    for bad in ([2.0, 0.0], [0.0], [np.nan, 0.0], [0.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match=r"Box\(-1.0, 1.0, \(2,\), float32\)"):
            point.step(np.array(bad, dtype=np.float32))
    v = reach.make_vec(SCRIPT, "grid", 4)
    v.reset(seed=0)
    buffer = v.step(np.full(4, 3, dtype=np.int64))[0]["observation"]
    before = buffer.copy()
    with pytest.raises(ValueError, match=r"action 9 \(copy 2\) is outside the action space Discrete\(4\)"):
        v.step(np.array([3, 3, 9, 3]))
    # refused before any copy moved: nothing was written
    np.testing.assert_array_equal(buffer, before)
    with pytest.raises(ValueError, match="3 actions for 4 copies"):
        v.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(ValueError, match="not integers"):
        v.step(np.full(4, 0.5))


def test_bad_arguments():
    with pytest.raises(ValueError, match="at least 1"):
        reach.make_vec(SCRIPT, "grid", 0)
    with pytest.raises(ValueError, match="seed"):
        reach.make(SCRIPT, "grid", seed=-1)
    with pytest.raises(ValueError, match="render_mode"):
        reach.make(SCRIPT, "grid", render_mode="human")
    with pytest.raises(ValueError, match="table"):
        reach.read_results(".", table="jobs")


def test_none_of_it_crashes_the_interpreter(tmp_path):
    """The same faults in a child interpreter: it exits 0 after catching them all."""
    bad = tmp_path / "bad.reach"
    bad.write_text(BROKEN)
    code = textwrap.dedent(
        f"""
        import numpy as np, reach
        faults = 0
        for call in (
            lambda: reach.check({str(bad)!r}),
            lambda: reach.make({str(SCRIPT)!r}, "grid").step(99),
            lambda: reach.make_vec({str(SCRIPT)!r}, "point", 2).step(np.full((2, 2), 7.0)),
            lambda: reach.make({str(SCRIPT)!r}, "grid").compute_reward(np.zeros(3), np.zeros(2), None),
            lambda: reach.read_results({str(tmp_path)!r}),
            lambda: reach.run({str(bad)!r}),
        ):
            try:
                call()
            except (reach.ReachError, ValueError):
                faults += 1
        print(faults)
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "6"
