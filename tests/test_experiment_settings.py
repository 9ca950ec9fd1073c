"""The command line's per-algorithm settings: SPSO's step floor from the experiment or the user."""

import pytest
from hydra import compose, initialize_config_module

from spso_jax.app.cli import experiment_algorithms
from spso_jax.app.config import check_config


def _algorithms(*overrides):
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(config_name="config", overrides=list(overrides))
    check_config(config)
    return experiment_algorithms(config)


@pytest.mark.parametrize(
    "experiment", ["paper", "radius_sweep", "averaged", "fixed_motion", "dynamic", "predictive"]
)
def test_dynamic_experiments_fly_spso_with_half_the_even_spacing_as_its_floor(experiment):
    algorithms = _algorithms(f"experiment={experiment}")
    assert algorithms["spso"]["step_floor"] == 0.5
    assert all(
        "step_floor" not in settings for name, settings in algorithms.items() if name != "spso"
    )


def test_static_plans_keep_the_reference_box_and_the_user_has_the_last_word():
    assert _algorithms("experiment=plan")["spso"]["step_floor"] == 0.0
    assert _algorithms("algorithm.settings.step_floor=0.25")["spso"]["step_floor"] == 0.25
    assert _algorithms("experiment.step_floor=0")["spso"]["step_floor"] == 0.0
    assert "step_floor" not in _algorithms("experiment=radius_sweep", "algorithm=pso")["pso"]


def test_a_floor_out_of_range_is_refused_before_any_work():
    with pytest.raises(ValueError, match=r"experiment.step_floor must be in \[0, 2\], got 3"):
        _algorithms("experiment.step_floor=3")


def test_the_swarms_grouping_is_resolved_to_the_number_flown():
    algorithms = _algorithms()  # the paper experiment: SPSO, PSO and GA with 500 each
    assert (
        algorithms["spso"]["update_groups"] == algorithms["pso"]["update_groups"] == 10
    )  # groups of 50
    assert "update_groups" not in algorithms["ga"]
    assert _algorithms("algorithm.settings.update_groups=50")["spso"]["update_groups"] == 50
    assert _algorithms("population=120")["pso"]["update_groups"] == 2
