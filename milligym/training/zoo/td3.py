"""rl-zoo3 hyperparameters for td3 on MilliGait-v0 (from hyperparams/td3.json)."""

from milligym.training.zoo import zoo_hyperparams

hyperparams = zoo_hyperparams("td3")
