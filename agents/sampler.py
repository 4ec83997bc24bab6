"""Free-running rollouts: each env's worker runs its own copy of the policy, no lockstep.

SB3's on-policy algorithms step all the envs of a ``VecEnv`` together: every step waits for the
slowest env. In ``TrayCollab-v0`` one step is a whole pick-and-place (a decision), whose wall time
varies several-fold with the path, the stops and the person's timing, so two envs in lockstep
reach only about 1.45x one env's throughput on 2 cores (``perf_env`` prints this bound from
the measured spread of step times), however fast each env is.

Here each env's process collects its whole share of a rollout (``n_steps`` decisions) with a copy
of the current policy, sampling its actions from a generator of its own (seeded by the env's first
seeded reset: ``seed + rank``, as ``make_vec_env`` seeds the envs), and sends the transitions back
in one message. The envs wait for each other once per rollout instead of once per decision.
The rollout buffer then holds what SB3's own ``collect_rollouts`` would have stored for the same
actions (observations, actions, masks, rewards with the value bootstrap of a truncated episode,
episode starts, values and log-probabilities), so the update (the PPO epochs) is SB3's,
unchanged, with the same hyperparameters. With one env and a generator in the same state as
SB3's, the buffer is the same bit for bit (``tests/agents/test_sampler.py``).

What changes from SB3's loop: the callbacks' ``on_step`` calls (evaluation, checkpoints, the
progress bar) all come after the rollout's transitions are in, not between them, with the same
counts; the policy they see is the same, as the policy does not change within a rollout.

Use :class:`FreeRunningMaskablePPO` in place of ``MaskablePPO`` on a ``VecEnv`` whose envs are
wrapped in :class:`PolicyRollouts` (``make_vec_env(..., wrapper_class=PolicyRollouts)``); on
any other ``VecEnv``, or one inside a ``VecEnvWrapper`` (``VecFrameStack``, ``VecNormalize``:
what the trainer's policy sees, which a worker's copy would not; it warns), it is
``MaskablePPO``. The saved model is a plain ``MaskablePPO`` zip.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from sb3_contrib import MaskablePPO
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnvWrapper

__all__ = ["FreeRunningMaskablePPO", "PolicyRollouts"]


class PolicyRollouts(gym.Wrapper):
    """An env that can run a policy on itself for ``n_steps`` decisions (:meth:`collect`),
    continuing its episode across calls and resetting itself when one ends (as a ``VecEnv``
    does). Stepping it from outside (``step``/``reset``) works as for the env it wraps."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self._obs: np.ndarray | None = None
        self._start = True
        self._policy = None
        self._rng_state: th.Tensor | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None and self._rng_state is None:  # the worker's own stream, once
            self._rng_state = th.Generator().manual_seed(int(seed)).get_state()
        self._obs, self._start = obs, True
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._obs, self._start = obs, False
        return obs, reward, terminated, truncated, info

    def collect(
        self,
        n_steps: int,
        gamma: float,
        state_dict: dict[str, th.Tensor],
        policy=None,
        rng_state: th.Tensor | None = None,
    ) -> dict[str, Any]:
        """Run the policy (``policy``, a copy kept from the first call; ``state_dict``, its
        current parameters) for ``n_steps`` decisions. ``rng_state`` replaces this env's
        generator state (a test's handle on the draws). Returns the transitions as arrays over
        the steps, ``episodes``: (step, Monitor's ``episode`` info) of each episode that
        ended, and ``wall_s``, the collection's wall time."""
        if policy is not None:  # cloudpickled: a class plain pickle cannot send arrives too
            self._policy = policy.var if isinstance(policy, CloudpickleWrapper) else policy
        if self._policy is None:
            raise RuntimeError("collect() needs the policy on its first call")
        if self._obs is None:
            raise RuntimeError("collect() needs a reset() first")
        if rng_state is not None:
            self._rng_state = rng_state
        if self._rng_state is None:  # never reset with a seed: a fresh stream
            fresh = th.Generator()
            fresh.seed()
            self._rng_state = fresh.get_state()
        t0 = time.perf_counter()
        pol = self._policy
        pol.load_state_dict(state_dict)
        pol.set_training_mode(False)
        masks_of = self.env.get_wrapper_attr("action_masks")
        obs_l, act_l, rew_l, start_l, val_l, logp_l, mask_l = [], [], [], [], [], [], []
        episodes = []
        # the policy's draws from this env's own stream, whatever process this runs in (in a
        # DummyVecEnv that is the trainer's, whose global generator stays as it was)
        with th.random.fork_rng(devices=[]), th.no_grad():
            th.set_rng_state(self._rng_state)
            threads = th.get_num_threads()
            th.set_num_threads(1)
            try:
                for _ in range(n_steps):
                    obs, mask = self._obs, np.asarray(masks_of(), dtype=bool)
                    obs_t = pol.obs_to_tensor(obs)[0]
                    action, value, log_prob = pol(obs_t, action_masks=mask[None])
                    a = action.cpu().numpy()
                    new_obs, reward, terminated, truncated, info = self.env.step(int(a[0]))
                    reward = np.float32(reward)
                    if truncated and not terminated:  # bootstrap a timeout, as SB3 does
                        terminal = pol.obs_to_tensor(new_obs)[0]
                        reward = reward + gamma * pol.predict_values(terminal)[0]
                    obs_l.append(obs)
                    act_l.append(a)
                    rew_l.append(float(reward))
                    start_l.append(self._start)
                    val_l.append(value)
                    logp_l.append(log_prob)
                    mask_l.append(mask)
                    if terminated or truncated:
                        if "episode" in info:
                            episodes.append((len(obs_l) - 1, info["episode"]))
                        new_obs, _ = self.env.reset()
                        self._start = True
                    else:
                        self._start = False
                    self._obs = new_obs
                last_value = pol.predict_values(pol.obs_to_tensor(self._obs)[0])
            finally:
                th.set_num_threads(threads)
            self._rng_state = th.get_rng_state()
        return {
            "obs": np.stack(obs_l),
            "actions": np.concatenate(act_l),
            "rewards": np.asarray(rew_l, dtype=np.float32),
            "episode_starts": np.asarray(start_l, dtype=np.float32),
            "values": th.cat(val_l).flatten(),
            "log_probs": th.cat(logp_l).flatten(),
            "action_masks": np.stack(mask_l),
            "last_value": last_value.flatten(),
            "last_start": self._start,
            "last_obs": self._obs,
            "episodes": episodes,
            "wall_s": time.perf_counter() - t0,
        }


class FreeRunningMaskablePPO(MaskablePPO):
    """``MaskablePPO`` whose rollouts come from :class:`PolicyRollouts` envs, each running its
    own copy of the policy (module docstring); the PPO update is ``MaskablePPO``'s."""

    def _setup_learn(self, *args, **kwargs):
        out = super()._setup_learn(*args, **kwargs)
        self._free = all(self.env.env_is_wrapped(PolicyRollouts))
        if self._free and isinstance(self.env, VecEnvWrapper):
            # a VecEnv wrapper (frame stacking, normalisation) changes what the policy sees
            # in the trainer's process, which the workers' own copies would not see: SB3's loop
            warnings.warn(
                f"FreeRunningMaskablePPO: the VecEnv is wrapped ({type(self.env).__name__}), "
                "which the workers' copies of the policy would bypass; collecting in lockstep "
                "(wrap each env instead, inside PolicyRollouts)",
                stacklevel=2,
            )
            self._free = False
        self._workers_have_policy = False
        return out

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps, use_masking=True):
        if not getattr(self, "_free", False) or not use_masking:
            return super().collect_rollouts(
                env, callback, rollout_buffer, n_rollout_steps, use_masking
            )
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        state = {k: v.detach().cpu().clone() for k, v in self.policy.state_dict().items()}
        policy = None if self._workers_have_policy else CloudpickleWrapper(self.policy)
        parts = env.env_method("collect", n_rollout_steps, self.gamma, state, policy)
        self._workers_have_policy = True
        n_envs = env.num_envs
        ended = [dict(p["episodes"]) for p in parts]
        for t in range(n_rollout_steps):
            obs = np.stack([p["obs"][t] for p in parts])
            actions = np.array([p["actions"][t] for p in parts]).reshape(-1, 1)
            rewards = np.array([p["rewards"][t] for p in parts], dtype=np.float32)
            starts = np.array([p["episode_starts"][t] for p in parts], dtype=np.float32)
            values = th.stack([p["values"][t] for p in parts]).reshape(-1, 1)
            log_probs = th.stack([p["log_probs"][t] for p in parts])
            masks = np.stack([p["action_masks"][t] for p in parts])
            # what SB3's loop has at this step, for the callbacks and the episode buffer
            dones = np.array(
                [
                    bool(p["episode_starts"][t + 1])
                    if t + 1 < n_rollout_steps
                    else bool(p["last_start"])
                    for p in parts
                ]
            )
            infos = [{"episode": e[t]} if t in e else {} for e in ended]
            self.num_timesteps += n_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            rollout_buffer.add(obs, actions, rewards, starts, values, log_probs, action_masks=masks)
        self._last_obs = np.stack([p["last_obs"] for p in parts])
        self._last_episode_starts = dones
        last_values = th.cat([p["last_value"] for p in parts])
        rollout_buffer.compute_returns_and_advantage(last_values=last_values, dones=dones)
        callback.on_rollout_end()
        return True
