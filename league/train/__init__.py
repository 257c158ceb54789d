"""Single-process training of one learned agent against a fixed opponent (`league train`,
`league plot`); the league service (`league.service`) trains against a pool instead."""

from league.train.plot import plot_run
from league.train.trainer import (
    EPISODE_FIELDS,
    EPOCH_FIELDS,
    Trainer,
    TrainConfig,
    resume_config,
    summary_line,
)

__all__ = ["EPISODE_FIELDS", "EPOCH_FIELDS", "TrainConfig", "Trainer", "plot_run", "resume_config",
           "summary_line"]
