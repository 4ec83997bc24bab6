"""Policies beyond SB3's flat MLP: one that scores each compartment with one shared network
(MaskablePPO), and an LSTM policy masked by the observation itself (RecurrentPPO).

The default ``MlpPolicy`` maps the whole observation to one logit per action through a flat
MLP, so what it learns about compartment 3 tells it nothing about compartment 7: each rule must
be learnt twelve times over, from outcomes whose noise swamps one decision's worth (a decision
is worth about 0.05 targets per minute of an episode's score, which the person's futures spread
by about 1.1; the README's learned-collaboration section). :class:`CompartmentPolicy` shares
one scorer across the compartments instead (a permutation-equivariant policy over the tray, in
the spirit of Deep Sets, Zaheer et al., NeurIPS 2017, and of the attention policies that score
a set's items, Kool, van Hoof and Welling, ICLR 2019): the logit of filling compartment ``k``
is ``score(f_k, g)``, where ``f_k`` is what the observation says of that compartment
(:data:`COMPARTMENT_FEATURES`: its place against the TCP and the hand, whether it is filled,
allowed, the robot's or the person's target, how fast the hand closes on it) and ``g`` an
embedding of the whole observation; the wait (and the fetch, with the env's fetch decision)
take their logits from ``g``. Every compartment's experience trains the same scorer. The value
function is the default's MLP (``net_arch``) on the whole observation.

    python -m ttc_gym.agents.train --policy compartment ...

The compartments' places come from the env (``TrayCollabEnv.compartments``) as the policy's
``compartments`` argument, saved with the model. Measured against the flat MLP with the fetch
decision, it ties it (``docs/results/ppo_ttc_fetch_cp/``).

:class:`MaskedLstmPolicy` is sb3-contrib's ``RecurrentPPO`` policy (an LSTM over the episode's
observations, Hochreiter and Schmidhuber 1997, as in recurrent PPO for partially observed tasks)
with the env's action mask applied to its logits. ``RecurrentPPO`` takes no action masks, but
every bit of ``TrayCollabEnv.action_masks`` is in the observation (:func:`observed_mask`), so
the policy masks itself, the same way when it collects a rollout, when PPO re-evaluates the
rollout and when it acts: a masked action has probability 0 and never enters the update.

    python -m ttc_gym.agents.train --policy lstm ...
"""

from __future__ import annotations

import numpy as np
import torch as th
from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from torch import nn

from ttc_gym.envs.layout import ObsLayout

__all__ = [
    "COMPARTMENT_FEATURES", "POLICIES", "CompartmentPolicy", "MaskedLstmPolicy",
    "observed_mask",
]  # fmt: skip

COMPARTMENT_FEATURES = (
    "dx_tcp", "dy_tcp", "dz_tcp", "dist_tcp", "dx_hand", "dy_hand", "dz_hand", "dist_hand",
    "filled", "robot_may_fill", "robot_target", "human_target", "partner_closing", "x", "y",
)  # fmt: skip
"""What the scorer sees of compartment ``k``: its centre minus the TCP and minus the hand (m)
and those distances, its four flags, the hand's closing speed on it (m/s, as observed), and its
own place on the table (x, y, m: which compartment it is, for what the flags do not say)."""


class CompartmentNet(nn.Module):
    """The actor (the shared compartment scorer, the wait's and fetch's logits) and the critic
    (an MLP on the observation) of :class:`CompartmentPolicy`: SB3's ``mlp_extractor``, whose
    actor latent is the logits themselves.

    Args:
        obs_dim: the observation's length (``ObsLayout(n).size``).
        n_actions: the action space's size (``n + 1``, or ``n + 2`` with the fetch decision).
        compartments: the compartments' centres, (n, 3), m.
        hidden: the width of the embedding and of the scorer's layers.
        vf_arch: the critic's hidden layers.
    """

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        compartments: np.ndarray,
        hidden: int = 64,
        vf_arch: tuple[int, ...] = (64, 64),
    ):
        super().__init__()
        c = np.asarray(compartments, dtype=np.float32)
        n = len(c)
        if c.shape != (n, 3) or n < 1:
            raise ValueError(f"compartments must be (n, 3) centres, got shape {c.shape}")
        layout = ObsLayout(n)
        if layout.size != obs_dim:
            raise ValueError(
                f"the observation has {obs_dim} elements, a tray of {n} compartments {layout.size}"
            )
        if n_actions not in (n + 1, n + 2):
            allowed = f"n + 1 or n + 2 ({n + 1}, {n + 2})"
            raise ValueError(f"n_actions must be {allowed}, got {n_actions}")
        self.n, self.n_extra, self.layout = n, n_actions - n, layout
        self.register_buffer("centres", th.as_tensor(c))
        self.embed = nn.Sequential(nn.Linear(obs_dim, hidden), nn.Tanh())
        width = len(COMPARTMENT_FEATURES) + hidden
        self.scorer = nn.Sequential(
            nn.Linear(width, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh(),
            nn.Linear(hidden, 1),
        )  # fmt: skip
        self.extra = nn.Linear(hidden, self.n_extra)  # the wait (and the fetch)
        layers, last = [], obs_dim
        for w in vf_arch:
            layers += [nn.Linear(last, w), nn.Tanh()]
            last = w
        self.value = nn.Sequential(*layers)
        self.latent_dim_pi, self.latent_dim_vf = n_actions, last

    def compartment_features(self, obs: th.Tensor) -> th.Tensor:
        """(batch, n, len(COMPARTMENT_FEATURES)): :data:`COMPARTMENT_FEATURES` of each one."""
        L, c = self.layout, self.centres
        to_tcp = c - obs[:, None, L.tcp]
        to_hand = c - obs[:, None, L.hand]
        flags = [obs[:, L.filled], obs[:, L.robot_may_fill], obs[:, L.robot_target],
                 obs[:, L.human_target], obs[:, L.partner_closing]]  # fmt: skip
        place = c[None, :, :2].expand(len(obs), -1, -1)
        return th.cat(
            [
                to_tcp,
                th.linalg.vector_norm(to_tcp, dim=-1, keepdim=True),
                to_hand,
                th.linalg.vector_norm(to_hand, dim=-1, keepdim=True),
                th.stack(flags, dim=-1),
                place,
            ],
            dim=-1,
        )

    def forward_actor(self, obs: th.Tensor) -> th.Tensor:
        g = self.embed(obs)
        f = self.compartment_features(obs)
        scores = self.scorer(th.cat([f, g[:, None, :].expand(-1, self.n, -1)], dim=-1))
        return th.cat([scores[..., 0], self.extra(g)], dim=-1)

    def forward_critic(self, obs: th.Tensor) -> th.Tensor:
        return self.value(obs)

    def forward(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        return self.forward_actor(obs), self.forward_critic(obs)


class CompartmentPolicy(MaskableActorCriticPolicy):
    """MaskablePPO's policy with the shared compartment scorer (module docstring).

    Args:
        compartments: the compartments' centres, (n, 3), m (the env's ``compartments``).
        net_arch: the critic's hidden layers (a list, or a dict whose ``vf`` is used).
        Other arguments: as ``MaskableActorCriticPolicy``.
    """

    def __init__(self, observation_space, action_space, lr_schedule, compartments=None, **kwargs):
        if compartments is None:
            raise ValueError("CompartmentPolicy needs compartments, the env's (n, 3) centres")
        self.compartments = np.asarray(compartments, dtype=np.float64).tolist()
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build_mlp_extractor(self) -> None:
        arch = self.net_arch
        vf = arch.get("vf", (64, 64)) if isinstance(arch, dict) else (arch or (64, 64))
        self.mlp_extractor = CompartmentNet(
            self.features_dim, int(self.action_space.n), np.array(self.compartments),
            vf_arch=tuple(vf),
        )  # fmt: skip

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        # the actor's latent is the logits already; their last layers start small, as SB3
        # starts its action_net, so that the first policy is near uniform
        self.action_net = nn.Identity()
        for layer in (self.mlp_extractor.scorer[-1], self.mlp_extractor.extra):
            nn.init.orthogonal_(layer.weight, gain=0.01)
            nn.init.zeros_(layer.bias)
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    def _get_constructor_parameters(self) -> dict:
        data = super()._get_constructor_parameters()
        data["compartments"] = self.compartments
        return data


MASKED_LOGIT = -1e8
"""A masked action's logit (sb3-contrib's masked categorical uses the same): its probability
is 0 in float32, and its log-probability stays finite."""


def observed_mask(obs: th.Tensor, n_actions: int) -> th.Tensor:
    """The env's action mask (``TrayCollabEnv.action_masks``) read from a batch of observations
    (batch, ``ObsLayout(n).size``): compartment ``k`` is allowed when it is not filled and the
    robot may fill it, the wait always, and the fetch (action ``n + 1``, with ``n_actions`` =
    ``n + 2``) while the gripper is empty and a compartment is allowed."""
    L = ObsLayout.of_size(obs.shape[-1]) if obs.ndim == 2 else None
    if L is None:
        raise ValueError(f"obs must be (batch, ObsLayout(n).size), got shape {tuple(obs.shape)}")
    n = L.n
    if n_actions not in (n + 1, n + 2):
        allowed = f"{n + 1} or {n + 2} for {n} compartments"
        raise ValueError(f"n_actions must be {allowed}, got {n_actions}")
    fill = (obs[:, L.filled] < 0.5) & (obs[:, L.robot_may_fill] > 0.5)
    parts = [fill, th.ones_like(fill[:, :1])]
    if n_actions == n + 2:
        parts.append(((obs[:, L.holding] < 0.5) & fill.any(dim=1))[:, None])
    return th.cat(parts, dim=1)


class MaskedLstmPolicy(RecurrentActorCriticPolicy):
    """``RecurrentPPO``'s LSTM policy whose logits are masked by :func:`observed_mask` of the
    observations it is given (module docstring). Arguments: as ``RecurrentActorCriticPolicy``
    (``lstm_hidden_size``, ``enable_critic_lstm``, ``net_arch`` after the LSTM, ...)."""

    _obs: th.Tensor | None = None

    def _masked(self, method, obs, *args):
        self._obs = obs
        try:
            return method(obs, *args)
        finally:
            self._obs = None

    def forward(self, obs, lstm_states, episode_starts, deterministic=False):
        return self._masked(super().forward, obs, lstm_states, episode_starts, deterministic)

    def get_distribution(self, obs, lstm_states, episode_starts):
        return self._masked(super().get_distribution, obs, lstm_states, episode_starts)

    def evaluate_actions(self, obs, actions, lstm_states, episode_starts):
        return self._masked(super().evaluate_actions, obs, actions, lstm_states, episode_starts)

    def _get_action_dist_from_latent(self, latent_pi):
        logits = self.action_net(latent_pi)
        if self._obs is None:
            raise RuntimeError("MaskedLstmPolicy needs the observation to mask its logits")
        mask = observed_mask(self._obs.reshape(len(logits), -1), logits.shape[-1])
        return self.action_dist.proba_distribution(logits.masked_fill(~mask, MASKED_LOGIT))


POLICIES = {"mlp": "MlpPolicy", "compartment": CompartmentPolicy, "lstm": MaskedLstmPolicy}
"""``--policy`` names: SB3's flat MLP (the shipped planners'), the shared scorer, and the
masked LSTM (``RecurrentPPO`` trains the recurrent ones, ``MaskablePPO`` the others)."""
