"""Threat motion: its invariants over thousands of random steps, determinism and batching."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import paper_scenario, synthetic_terrain
from spso_jax.flight.motion import drift_threats, initial_headings, move_threats
from spso_jax.problem.geometry import point_segment_distance


@pytest.fixture(scope="module")
def scenario():
    """The paper's scenario on the synthetic map."""
    return paper_scenario(synthetic_terrain())


def _walk(scenario, key, radius, steps):
    """A random walk of the UAV and the threats: (steps + 1, K, 4) layouts and (steps, 2) UAVs."""

    def step(threats, inputs):
        step_key, uav = inputs
        moved = move_threats(step_key, scenario._replace(threats=threats), uav, radius)
        return moved, moved

    uav_key, motion_key = jax.random.split(key)
    uavs = jax.random.uniform(
        uav_key, (steps, 2), minval=jnp.array([1.0, 1.0]), maxval=jnp.array([1045.0, 879.0])
    )
    _, layouts = jax.lax.scan(step, scenario.threats, (jax.random.split(motion_key, steps), uavs))
    return np.concatenate([np.asarray(scenario.threats)[None], np.asarray(layouts)]), np.asarray(
        uavs
    )


@pytest.mark.parametrize("radius", [50.0, 100.0, 200.0])
def test_invariants_over_thousands_of_steps(scenario, radius):
    layouts, uavs = _walk(scenario, jax.random.key(int(radius)), radius, 2000)
    before, after = layouts[:-1], layouts[1:]
    step = np.hypot(*(after[..., :2] - before[..., :2]).transpose(2, 0, 1))
    assert np.all(step <= radius * (1 + 1e-5) + 1e-3)
    np.testing.assert_array_equal(after[..., 2:], before[..., 2:])  # heights and radii kept
    moved = step > 0
    assert moved.mean() > 0.9, "threats hardly ever found a valid place"
    # every pair apart, always (a threat that stays was respected by the others' moves)
    gaps = np.hypot(
        after[:, :, None, 0] - after[:, None, :, 0], after[:, :, None, 1] - after[:, None, :, 1]
    )
    sizes = after[:, :, None, 3] + after[:, None, :, 3]
    off_diagonal = ~np.eye(after.shape[1], dtype=bool)[None]
    assert np.all((gaps >= sizes - 1e-3) | ~off_diagonal)
    # a threat that moved is inside the map and clear of the UAV and of the goal
    x, y, r = after[..., 0], after[..., 1], after[..., 3]
    assert np.all(((x >= 1) & (x <= 1045) & (y >= 1) & (y <= 879))[moved])
    assert np.all((np.hypot(x - uavs[:, None, 0], y - uavs[:, None, 1]) > r + 1 - 1e-3)[moved])
    goal = np.asarray(scenario.goal)
    assert np.all((np.hypot(x - goal[0], y - goal[1]) > r + 1 - 1e-3)[moved])


def test_candidates_are_uniform_in_the_disc():
    # one small threat alone in the middle of the map: every candidate is valid, so the first is
    # taken
    scenario = paper_scenario(synthetic_terrain(), threats=[(500.0, 450.0, 100.0, 5.0)])
    uav = jnp.array([100.0, 100.0])
    keys = jax.random.split(jax.random.key(0), 4000)
    moved = jax.vmap(lambda k: move_threats(k, scenario, uav, 80.0))(keys)
    distance = np.hypot(moved[:, 0, 0] - 500.0, moved[:, 0, 1] - 450.0)
    assert abs(distance.mean() - 2 / 3 * 80.0) < 1.5  # E|d| = 2R/3 for a uniform disc
    assert (
        abs((distance < 40.0).mean() - 0.25) < 0.03
    )  # area fraction of the inner half-radius disc


def test_same_key_same_motion_and_none_without_threats(scenario):
    uav = jnp.array([200.0, 100.0])
    first = move_threats(jax.random.key(5), scenario, uav, 50.0)
    np.testing.assert_array_equal(first, move_threats(jax.random.key(5), scenario, uav, 50.0))
    assert not np.array_equal(first, move_threats(jax.random.key(6), scenario, uav, 50.0))
    empty = scenario._replace(threats=jnp.zeros((0, 4)))
    assert move_threats(jax.random.key(5), empty, uav, 50.0).shape == (0, 4)


def test_vmap_over_radii(scenario):
    uav = jnp.array([200.0, 100.0])
    radii = jnp.array([0.0, 50.0, 200.0])
    batched = jax.vmap(lambda r: move_threats(jax.random.key(1), scenario, uav, r))(radii)
    np.testing.assert_array_equal(batched[0], scenario.threats)  # radius 0 keeps every threat
    for i in (1, 2):
        np.testing.assert_allclose(
            batched[i], move_threats(jax.random.key(1), scenario, uav, radii[i]), rtol=1e-6
        )


def _open_field():
    from spso_jax import make_scenario, synthetic_terrain

    threats = [(300.0, 300.0, 150.0, 20.0), (700.0, 300.0, 150.0, 20.0)]
    return make_scenario(
        synthetic_terrain(), (100.0, 800.0, 150.0), (1000.0, 800.0, 150.0), threats
    )


def test_noiseless_drift_is_constant_velocity():
    from spso_jax.flight.motion import drift_threats

    scenario = _open_field()
    headings = jnp.asarray([0.3, 2.0])
    layouts = [scenario.threats]
    drift = jax.jit(
        lambda key, threats: drift_threats(
            key,
            scenario._replace(threats=threats),
            jnp.asarray([100.0, 800.0]),
            headings,
            12.0,
            turn_noise=0.0,
        )
    )
    for step in range(5):
        moved, new_headings = drift(jax.random.key(step), layouts[-1])
        np.testing.assert_allclose(new_headings, headings, atol=1e-5)
        layouts.append(moved)
    steps = np.diff(np.asarray([layout[:, :2] for layout in layouts]), axis=0)  # (5, K, 2)
    expected = 12.0 * np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    np.testing.assert_allclose(steps, np.broadcast_to(expected, steps.shape), atol=1e-3)


def test_drift_turns_away_at_the_edge_and_keeps_the_invariants():
    from spso_jax.flight.motion import drift_threats

    scenario = _open_field()
    threats = scenario.threats.at[0, :2].set(
        jnp.asarray([1040.0, 300.0])
    )  # heading into the east edge
    moved, headings = drift_threats(
        jax.random.key(0),
        scenario._replace(threats=threats),
        jnp.asarray([100.0, 800.0]),
        jnp.asarray([0.0, 1.0]),
        30.0,
        turn_noise=0.0,
    )
    assert float(moved[0, 0]) == pytest.approx(1010.0, abs=1e-3)  # reflected: moved west
    assert abs(float(jnp.cos(headings[0])) + 1.0) < 1e-5
    layout, heading = scenario.threats, jnp.asarray([0.5, -2.0])
    uav = jnp.asarray([500.0, 600.0])
    drift = jax.jit(
        lambda key, threats, heading: drift_threats(
            key, scenario._replace(threats=threats), uav, heading, 60.0
        )
    )
    for step in range(300):
        layout, heading = drift(jax.random.key(step), layout, heading)
        xy, r = np.asarray(layout[:, :2]), np.asarray(layout[:, 3])
        assert (xy >= 1).all() and (xy[:, 0] <= 1045).all() and (xy[:, 1] <= 879).all()
        assert np.hypot(*(xy[0] - xy[1])) >= r[0] + r[1]
        assert (np.hypot(*(xy - np.asarray(uav)).T) > r + 1.0).all()


def _segment_clearances(layouts, a, b, drone=1.0):
    """(T, K) horizontal distance of each threat's collision zone (R + D) from the segments a-b.

    layouts: (T, K, 4); a, b: (T, 2).
    """
    centres = jnp.asarray(layouts[..., :2])
    distance = np.asarray(
        point_segment_distance(centres, jnp.asarray(a)[:, None], jnp.asarray(b)[:, None])
    )
    return distance - (np.asarray(layouts)[..., 3] + drone)


@pytest.mark.parametrize("model", ["random_walk", "drifting"])
@pytest.mark.parametrize("radius", [50.0, 200.0])
def test_moves_keep_the_uavs_current_segment_clear(scenario, model, radius):
    """Over random UAV segments: a threat that moves lands clear of the segment the UAV is flying
    (and of the goal); one that stays was clear before, so nothing ever jumps onto the segment."""

    def step(carry, inputs):
        threats, headings = carry
        key, uav, end = inputs
        here = scenario._replace(threats=threats)
        if model == "drifting":
            moved, headings = drift_threats(key, here, uav, headings, radius, segment_end=end)
        else:
            moved = move_threats(key, here, uav, radius, segment_end=end)
        return (moved, headings), moved

    steps = 600
    uav_key, end_key, motion_key = jax.random.split(jax.random.key(int(radius) + len(model)), 3)
    low, high = jnp.array([1.0, 1.0]), jnp.array([1045.0, 879.0])
    uavs = jax.random.uniform(uav_key, (steps, 2), minval=low, maxval=high)
    ends = jnp.clip(uavs + jax.random.normal(end_key, (steps, 2)) * 150.0, low[None], high[None])
    headings = initial_headings(jax.random.key(0), scenario.threats.shape[0])
    _, layouts = jax.jit(
        lambda: jax.lax.scan(
            step, (scenario.threats, headings), (jax.random.split(motion_key, steps), uavs, ends)
        )
    )()
    before = np.concatenate([np.asarray(scenario.threats)[None], np.asarray(layouts)[:-1]])
    after = np.asarray(layouts)
    moved = np.hypot(*(after[..., :2] - before[..., :2]).transpose(2, 0, 1)) > 0  # (steps, K)
    assert moved.mean() > 0.5, "threats hardly ever found a valid place"
    clear_before = _segment_clearances(before, uavs, ends) > 0
    clear_after = _segment_clearances(after, uavs, ends)
    # a moved threat clears the segment by the motion's margin; a staying one is where it was
    assert np.all(clear_after[moved] > 0)
    assert np.all(clear_after[clear_before] > 0)
    goal = np.asarray(scenario.goal)
    goal_gap = np.hypot(after[..., 0] - goal[0], after[..., 1] - goal[1]) - (after[..., 3] + 1.0)
    assert np.all(goal_gap[moved] > 0)
    assert moved.sum() > steps
