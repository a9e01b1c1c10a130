"""rl-zoo3 hyperparameters for sac on MilliGait-v0 (from hyperparams/sac.json)."""

from milligym.training.zoo import zoo_hyperparams

hyperparams = zoo_hyperparams("sac")
