r"""Residual RL on the Liapunov expert: the agent learns a correction, starting *at* the expert.

Design
------
**The residual lives in the environment, not in the policy.** The env runs in its
expert-in-the-loop mode (:func:`residual_env_kwargs`): the agent's action ``a`` in ``[-1, 1]^4``
is a residual, and in every RK4 stage the env applies
``clip(expert(s) + scale * a * bound, -bound, bound)``, the expert evaluated on the stage state,
exactly as the paper integrates its closed loop. Hence

* what the algorithm samples, stores and learns from is the residual itself: PPO's log-probs and
  SAC/TD3's replay buffer hold ``a``, and the transition ``(s, a) -> s'`` is a Markov transition
  of the wrapped env. An alternative that adds the expert's action *outside* the env (a policy
  wrapper) would make the replay buffer hold ``expert + a`` while the actor outputs ``a``, which
  breaks off-policy learning unless every stored action is rewritten;
* a zero residual reproduces the expert's closed-loop trajectory bit for bit (tested), which a
  zero-order-hold ``expert(s_k) + a`` could not: it shifts Example 1 by 0.2 time units.

**Training starts exactly at the expert** (:func:`zero_init_actor`): the last linear layer of the
actor is zeroed, so the *deterministic* policy outputs ``a = 0``:

* PPO / A2C: the Gaussian mean ``action_net`` is zero; exploration is the state-independent
  ``log_std`` (set it with ``policy_kwargs: log_std_init``);
* SAC: the pre-tanh mean ``mu`` is zero, so ``tanh(mu) = 0``; the ``log_std`` head is zeroed to a
  constant ``log_std_init`` (default :data:`SAC_LOG_STD_INIT`, std 0.22) instead of the ~1 of a
  random head, which after the tanh squashing would explore almost uniformly;
* TD3: the deterministic actor ends in ``Linear -> Tanh``; the Linear is zeroed (and copied to
  the target actor); exploration is the configured action noise.

The uniform-random warm-up of SAC/TD3 (``learning_starts``) would throw the expert away for those
steps; residual configs set it to 0 so even the first transitions are expert + small noise.

**Optional critic warm-up** (:class:`CriticWarmup`, ``critic_warmup: N`` in the hyperparameters):
for the first ``N`` steps the actor (and, for SAC, the entropy coefficient) is restored to its
zero-initialised state before every rollout, so only the critic / value function learns, on
rollouts of the expert (plus exploration noise). Without it the first actor updates follow the
gradient of a random critic and walk away from the expert before the critic knows its value.

Why residual SAC and TD3 collapse on the points
-----------------------------------------------
Measured on the current task (bound 15, 10 RK4 steps per decision, the honest reward), one seed
each, 50 evaluation episodes every 10k steps: residual SAC with the packaged settings is at 100 %
after 10k steps, 80 % at 20k and 0 % from 30k on; residual TD3 holds 96-100 % to 40k, then falls to
24 % at 50k and 2 % at 60k (docs/research/residual-cost.md). What breaks is the actor's *mean*, not its
noise. The collapsed SAC actor outputs a nearly constant residual, mean (-0.40, -0.31, -0.10,
-0.12), mean |a| 0.46. A constant offset c on all four actions costs the expert nothing up to c =
0.2 and every success at c = 0.4: the expert's restoring force then balances the offset outside the
success disk (``python benchmarks/residual_offset.py``, results/residual_offset.md). Why the mean
drifts, as we read it (not isolated by an experiment): with the expert in the loop, the residual
barely changes the reward over a decision (the expert compensates it), so the critic's gradient
with respect to the action is mostly its own approximation error, and the actor climbs that error.
Nothing pulls it back before it crosses the tolerance, because the only term that separates "at the
target" from "held 2 units away" is the success bonus at the end of the episode. On the first
version of the task (bound 150) the margin was ten times smaller: an offset of 0.05 already broke
every episode.
"""

from __future__ import annotations

import copy

import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from agents.envs import RESIDUAL_MODE_KWARG, RESIDUAL_SCALE_KWARG, residual_env_kwargs  # noqa: F401

#: SAC's constant exploration log-std at the start of residual training (std ~0.22)
SAC_LOG_STD_INIT = -1.5


def _last_linear(module: th.nn.Module) -> th.nn.Linear:
    layers = [m for m in module.modules() if isinstance(m, th.nn.Linear)]
    if not layers:
        raise ValueError(f"{type(module).__name__} has no linear layer to zero")
    return layers[-1]


@th.no_grad()
def _zero(layer: th.nn.Linear, bias: float = 0.0) -> None:
    layer.weight.zero_()
    layer.bias.fill_(bias)


def zero_init_actor(model, log_std_init: float | None = None) -> None:
    """Zero the actor's last layer of an SB3 ``model`` (PPO, A2C, SAC, TD3) so its
    deterministic action is 0 (the expert); see the module docstring."""
    policy = model.policy
    if hasattr(policy, "action_net"):  # PPO, A2C: Gaussian mean head
        _zero(policy.action_net)
    elif hasattr(policy, "actor") and hasattr(policy.actor, "log_std"):  # SAC
        _zero(policy.actor.mu)
        if isinstance(policy.actor.log_std, th.nn.Linear):
            _zero(policy.actor.log_std, SAC_LOG_STD_INIT if log_std_init is None else log_std_init)
    elif hasattr(policy, "actor_target"):  # TD3
        _zero(_last_linear(policy.actor.mu))
        policy.actor_target.load_state_dict(policy.actor.state_dict())
    else:
        raise ValueError(f"residual initialisation does not know {type(policy).__name__}")


def _actor_parts(model) -> dict[str, object]:
    """The objects that make up the actor of ``model`` (restored during critic warm-up)."""
    policy = model.policy
    if hasattr(policy, "action_net"):
        parts = {"net": policy.mlp_extractor.policy_net, "head": policy.action_net}
        if isinstance(getattr(policy, "log_std", None), th.nn.Parameter):
            parts["log_std"] = policy.log_std
        return parts
    parts = {"actor": policy.actor, "actor_opt": policy.actor.optimizer}
    if hasattr(policy, "actor_target"):
        parts["actor_target"] = policy.actor_target
    if getattr(model, "log_ent_coef", None) is not None:
        parts["log_ent_coef"] = model.log_ent_coef
        parts["ent_opt"] = model.ent_coef_optimizer
    return parts


def _snapshot(obj):
    if isinstance(obj, th.Tensor):
        return obj.detach().clone()
    return copy.deepcopy(obj.state_dict())


@th.no_grad()
def _restore(obj, state) -> None:
    if isinstance(obj, th.Tensor):
        obj.copy_(state)
    else:
        obj.load_state_dict(state)


class CriticWarmup(BaseCallback):
    """Keep the actor at its initial (expert) state for the first ``n_steps`` env steps, so
    only the critic learns; see the module docstring."""

    def __init__(self, n_steps: int, verbose: int = 0):
        super().__init__(verbose)
        self.n_steps = int(n_steps)
        self._saved: dict[str, object] = {}

    def _on_training_start(self) -> None:
        if self.model.num_timesteps < self.n_steps:
            self._saved = {k: _snapshot(v) for k, v in _actor_parts(self.model).items()}

    def _on_rollout_start(self) -> None:
        if not self._saved:
            return
        parts = _actor_parts(self.model)
        for key, state in self._saved.items():
            _restore(parts[key], state)
        if self.model.num_timesteps >= self.n_steps:
            self._saved = {}

    def _on_step(self) -> bool:
        return True
