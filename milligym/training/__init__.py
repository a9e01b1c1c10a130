"""Training MilliGait-v0 agents with stable-baselines3 (used by ``train.py``)."""
