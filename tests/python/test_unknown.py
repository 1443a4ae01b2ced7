"""global.map_knowledge observed (issue 31) from Python: the env plans its first waypoints on
what the robot has seen, and socnav.evaluate reports what it cost."""
import numpy as np

import socnav
from conftest import SMALL
from test_evaluate import QUICK_EVAL


def first_obs(knowledge):
    overrides = dict(SMALL, **{"global.map_knowledge": knowledge})
    with socnav.VectorEnv(num_envs=4, threads=1, overrides=overrides) as env:
        obs, _ = env.reset(seed=3)
        return obs["vector"].copy()


def test_observed_waypoints_differ_from_the_known_maps_and_the_rest_is_the_same():
    full, observed = first_obs("full"), first_obs("observed")
    # The goal (floats 0-1) and the pedestrian slots are the same episode's; the waypoints
    # (2-11) come from a plan on the first view, not on the whole map.
    assert np.array_equal(full[:, :2], observed[:, :2])
    assert np.array_equal(full[:, 14:26], observed[:, 14:26])
    assert not np.array_equal(full[:, 2:12], observed[:, 2:12])


def test_belief_grows_as_the_robot_looks_around():
    # No pedestrians, so no collision ends the episode (and resets the belief) while it turns.
    overrides = dict(SMALL, **{"global.map_knowledge": "observed", "crowd.peds_min": 0,
                               "crowd.peds_max": 0})
    with socnav.VectorEnv(num_envs=2, threads=1, overrides=overrides) as env:
        env.reset(seed=3)
        first = env.belief(0)
        assert first.dtype == np.uint8 and set(np.unique(first)) <= {0, 1, 2}
        seen = (first > 0).sum()
        assert seen > 0
        for _ in range(20):
            env.step(np.tile(np.array([[0.0, 1.0]], np.float32), (2, 1)))  # turn on the spot
        assert (env.belief(0) > 0).sum() > seen
    with socnav.VectorEnv(num_envs=1, threads=1, overrides=SMALL) as env:
        env.reset(seed=3)
        assert env.belief(0) is None


def test_evaluate_reports_the_planning_block(tmp_path):
    res = {}
    for knowledge in ("full", "observed"):
        res[knowledge] = socnav.evaluate(
            QUICK_EVAL, local="straight", global_="astar", out=tmp_path / knowledge,
            overrides={"episode.max_steps": 120, "eval.peds": [3], "eval.episodes": 2,
                       "global.map_knowledge": knowledge})
        assert res[knowledge]["map_knowledge"] == knowledge
    assert res["full"]["pooled"]["planning"]["discovery_replans"] == 0
    assert res["observed"]["pooled"]["planning"]["discovery_replans"] > 0
