"""The learned policy's config: recipes, overrides, validation in one place, the round trip
through config.json, and the CLI flags that reach it."""

from __future__ import annotations

import json
from dataclasses import fields

import pytest

from regrasp.cli.main import build_parser
from regrasp.errors import ConfigError
from regrasp.policy.config import RECIPES, PolicyConfig, recipe, recipe_name
from regrasp.sim.config import LIFT_THRESHOLD, MAX_REGRASPS


def test_the_paper_recipe_is_the_papers_planner():
    paper = RECIPES["paper"]
    assert (paper.search, paper.objective, paper.threshold) == ("random", "max_success", 0.9)
    assert (paper.max_regrasps, paper.stay_near_start, paper.unsure_fallback) == (10, False, "lift")
    assert paper == PolicyConfig() and recipe_name(paper) == "paper"


def test_the_recommended_recipe_differs_from_the_paper_in_its_two_measured_options():
    rec, paper = RECIPES["recommended"], RECIPES["paper"]
    differ = {
        f.name for f in fields(PolicyConfig) if getattr(rec, f.name) != getattr(paper, f.name)
    }
    assert differ == {"stay_near_start", "unsure_fallback"}
    assert rec.stay_near_start and rec.unsure_fallback == "cylinder"


def test_overrides_replace_fields_and_none_keeps_the_recipes():
    c = recipe("recommended", threshold=0.8, kappa=None)
    assert c.threshold == 0.8 and c.kappa == RECIPES["recommended"].kappa and c.stay_near_start
    assert recipe_name(c) is None  # no longer a recipe
    with pytest.raises(ConfigError, match="recipe must be one of"):
        recipe("best")
    with pytest.raises(ConfigError, match="has no field"):
        recipe("paper", touch_first=True)


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("threshold", 1.0, "threshold must be within"),
        ("threshold", 0.0, "threshold must be within"),
        ("threshold", float("nan"), "threshold must be within"),
        ("max_regrasps", -1, "max_regrasps must be a whole number"),
        ("max_regrasps", True, "max_regrasps must be a whole number"),
        ("kappa", -0.5, "kappa must be at least 0"),
        ("trust_region", 1.5, "trust_region must be within"),
        ("search", "grid", "search must be one of"),
        ("objective", "tradeoff", "objective must be one of"),
        ("unsure_fallback", "cylindre", "unsure_fallback must be one of"),
        ("precision", "fp16", "precision must be one of"),
    ],
)
def test_bad_values_are_refused_in_one_place(field, value, message):
    with pytest.raises(ConfigError, match=message):
        PolicyConfig(**{field: value})


def test_cem_takes_only_the_objectives_it_can_optimise():
    with pytest.raises(ConfigError, match="of the cem search"):
        PolicyConfig(search="cem", objective="min_force")
    assert PolicyConfig(search="cem", objective="pessimistic").search == "cem"


def test_the_config_round_trips_through_json_and_refuses_unknown_keys():
    c = recipe("recommended", search="cem", trust_region=0.25, precision="fp32")
    assert PolicyConfig.from_dict(json.loads(json.dumps(c.to_dict()))) == c
    with pytest.raises(ConfigError, match="unknown field"):
        PolicyConfig.from_dict({**c.to_dict(), "lift_rule": "threshold"})


@pytest.mark.parametrize("command", ["evaluate", "record", "min-force", "oracle", "collect"])
def test_every_policy_command_takes_a_recipe_and_its_overrides(command):
    from regrasp.cli.common import policy_config_from_args

    required = {
        "evaluate": ["--policy", "learned", "--out", "x"],
        "record": ["--out", "x.gif"],
        "min-force": ["--checkpoint", "c", "--out", "x"],
        "oracle": ["--out", "x"],
        "collect": ["--trials", "1", "--out", "x"],
    }[command]
    args = build_parser().parse_args(
        [
            command,
            *required,
            "--recipe",
            "recommended",
            "--no-stay-near-start",
            "--threshold",
            "0.7",
        ]
    )
    c = policy_config_from_args(args)
    assert c == recipe("recommended", stay_near_start=False, threshold=0.7)
    plain = policy_config_from_args(build_parser().parse_args([command, *required]))
    assert plain == RECIPES["paper"]


def test_the_protocols_defaults_are_the_shared_constants():
    assert (PolicyConfig().threshold, PolicyConfig().max_regrasps) == (LIFT_THRESHOLD, MAX_REGRASPS)
