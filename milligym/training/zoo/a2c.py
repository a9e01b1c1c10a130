"""rl-zoo3 hyperparameters for a2c on MilliGait-v0 (from hyperparams/a2c.json)."""

from milligym.training.zoo import zoo_hyperparams

hyperparams = zoo_hyperparams("a2c")
