"""`regrasp recipe --preset`: the networks' preset is part of the run's scale, so a run folder
of one preset does not resume as another."""

from __future__ import annotations

import pytest

from regrasp import fileio
from regrasp.cli.main import main
from regrasp.pipeline import recipe
from regrasp.pipeline.stages import Stages
from regrasp.sim.config import with_world


class Built(Exception):
    pass


def test_the_preset_reaches_every_training(tmp_path, monkeypatch):
    def fake(out, scale, *args, **kwargs):
        raise Built(scale)

    monkeypatch.setattr(recipe, "run_recipe", fake)
    with pytest.raises(Built) as built:
        main(["recipe", "--out", str(tmp_path / "r"), "--scale", "demo", "--preset", "lite0"])
    scale = built.value.args[0]
    assert scale.preset == "lite0" and scale.rounds == recipe.RECIPE_SCALES["demo"].rounds


def test_a_run_of_another_preset_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    fileio.claim_folder(out, "recipe", False)
    demo = recipe.RECIPE_SCALES["demo"]
    assert demo.preset == "cpu"
    Stages(out, demo, lambda line: None, with_world(None, "realistic"), out / recipe.META_FILE)
    before = (out / recipe.META_FILE).read_text()
    assert main(["recipe", "--out", str(out), "--scale", "demo", "--preset", "lite0"]) == 2
    err = capsys.readouterr().err
    assert "other settings" in err and len(err.strip().splitlines()) == 1
    assert (out / recipe.META_FILE).read_text() == before  # nothing of the run was touched
