"""The thesis's experiments, one command each (`league experiment run NAME`): the studies as
data (`catalog`), their budgets (`budget`), the runs (`runner`) and their figures, tables and
checked claims (`report`)."""

from league.experiments.budget import THESIS_BUDGET, Budget, scaled
from league.experiments.catalog import EXPERIMENTS, experiment
from league.experiments.runner import ExperimentConfig, ExperimentError, ExperimentRun

__all__ = ["EXPERIMENTS", "THESIS_BUDGET", "Budget", "ExperimentConfig", "ExperimentError", "ExperimentRun",
           "experiment", "scaled"]
