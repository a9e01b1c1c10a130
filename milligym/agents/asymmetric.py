"""An actor-critic whose critic sees more than its actor (an asymmetric actor-critic).

``train.py --critic privileged``: the training lanes give the *privileged* observation -
the tracked features first, then the course ahead and the realised robot
(:mod:`milligym.envs.sensing`) - and the network splits it. The actor reads only the
leading ``actor_features`` entries (the tracked observation), so the trained policy acts
on what a tracked robot senses; the critic reads all of them, so the advantages PPO
learns from are measured against a value that knows which barrier is ahead and how
strong this robot is - the variance a tracked value cannot explain. The value is used
only while training; deployed, the policy needs the tracked features alone
(:class:`~milligym.agents.sb3_policy.SB3Policy` fills the rest with zeros, which the
actor does not read).

Why this is a sound baseline for the policy gradient: the actor's action distribution
depends on the observation only, so a baseline that depends on the hidden state adds no
bias to the Monte-Carlo gradient (``E_a[grad log pi(a|o)] = 0`` for every hidden state).
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import MlpExtractor
from torch import nn


class PrivilegedCriticExtractor(nn.Module):
    """SB3's ``MlpExtractor`` with the actor's network on the first ``actor_features``
    entries of the features and the critic's on all ``feature_dim`` of them."""

    def __init__(
        self,
        feature_dim: int,
        net_arch: Any,
        activation_fn: type[nn.Module],
        actor_features: int,
        device: th.device | str = "auto",
    ) -> None:
        super().__init__()
        if not 0 < actor_features <= feature_dim:
            raise ValueError(
                f"actor_features must be in 1..{feature_dim} (the observation's size), got "
                f"{actor_features}"
            )
        self.actor_features = actor_features
        actor = MlpExtractor(actor_features, net_arch, activation_fn, device)
        critic = MlpExtractor(feature_dim, net_arch, activation_fn, device)
        self.policy_net, self.latent_dim_pi = actor.policy_net, actor.latent_dim_pi
        self.value_net, self.latent_dim_vf = critic.value_net, critic.latent_dim_vf

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.policy_net(features[..., : self.actor_features])

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return self.value_net(features)


class PrivilegedCriticPolicy(ActorCriticPolicy):
    """``MlpPolicy`` whose actor reads the first ``actor_features`` observation entries and
    whose critic reads them all (see the module docstring). Saved and loaded like any SB3
    policy (``actor_features`` is one of its constructor parameters)."""

    def __init__(self, *args: Any, actor_features: int, **kwargs: Any) -> None:
        self.actor_features = int(actor_features)
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = PrivilegedCriticExtractor(
            self.features_dim,
            net_arch=self.net_arch,
            activation_fn=self.activation_fn,
            actor_features=self.actor_features,
            device=self.device,
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "actor_features": self.actor_features}
