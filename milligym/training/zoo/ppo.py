"""rl-zoo3 hyperparameters for ppo on MilliGait-v0 (from hyperparams/ppo.json)."""

from milligym.training.zoo import zoo_hyperparams

hyperparams = zoo_hyperparams("ppo")
