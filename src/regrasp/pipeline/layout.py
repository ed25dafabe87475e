"""A run folder's layout: every path the demo writes and the report reads, named once.

data/                      self-supervised trials (COMPLETE when the stage finished)
data_r0/ .. data_rR/       or, built by the recipe, its collections (pipeline.recipe)
dataset_grid.png           example images
models/VARIANT/            first-round models (checkpoint.pt, metrics.json, ...)
table2/SET/POLICY/         Table 2 of one policy on one object set (metrics.json, ...)
data_on_policy/            on-policy trials (paper scale)
models_round2/VARIANT/     models retrained on both rounds
table2/hard_round2/POLICY/ the hard objects again, with the retrained models
crossval/                  Table 1 (``regrasp crossval --out RUN/crossval``)
min_force/ analyses/ episode.gif demo.json report.md report.html
learning_curve.png         an equal-budget or on-policy-rounds folder's curve
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

DONE_FILE = "COMPLETE"  # written into a collection folder when its stage has finished
ROUND2_SET = "hard_round2"  # the table2/ folder of the hard set after the on-policy round


@dataclass(frozen=True)
class RunLayout:
    root: Path

    @property
    def data(self) -> Path:
        return self.root / "data"

    def datasets(self) -> list[Path]:
        """The first round's data: ``data/``, or the recipe's ``data_r0 .. data_rR``."""
        if self.data.is_dir():
            return [self.data]
        return sorted(self.root.glob("data_r[0-9]*"), key=lambda p: int(p.name[6:]))

    @property
    def on_policy_data(self) -> Path:
        return self.root / "data_on_policy"

    @property
    def dataset_grid(self) -> Path:
        return self.root / "dataset_grid.png"

    def models(self, round2: bool = False) -> Path:
        return self.root / ("models_round2" if round2 else "models")

    def model(self, variant: str, round2: bool = False) -> Path:
        return self.models(round2) / variant

    @property
    def table2(self) -> Path:
        return self.root / "table2"

    def evaluation(self, set_folder: str, policy: str) -> Path:
        """``set_folder``: an object set's name, or ``ROUND2_SET``."""
        return self.table2 / set_folder / policy

    @property
    def crossval(self) -> Path:
        return self.root / "crossval"

    @property
    def min_force(self) -> Path:
        return self.root / "min_force"

    @property
    def analyses(self) -> Path:
        return self.root / "analyses"

    @property
    def episode_video(self) -> Path:
        return self.root / "episode.gif"

    @property
    def learning_curve(self) -> Path:
        return self.root / "learning_curve.png"

    @property
    def demo_meta(self) -> Path:
        return self.root / "demo.json"

    @property
    def report_md(self) -> Path:
        return self.root / "report.md"

    @property
    def report_html(self) -> Path:
        return self.root / "report.html"
