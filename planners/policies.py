"""The one registry of policy names: ``make_policy(name, **kwargs)``.

The interface (:class:`~planners.policy.Policy`, :class:`~planners.policy.RandomPolicy`,
:class:`~planners.policy.PolicyFeed`) lives in :mod:`planners.policy`; ``Policy`` and
``RandomPolicy`` are re-exported here. The learned policies load stable-baselines3 only when
built (:mod:`planners.learned` imports it lazily).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from iacodwa_gym.validation import reject_unknown
from planners.fusion import make_fusion_policy
from planners.learned import GuidedPolicy, LearnedPolicy
from planners.policy import Policy, PolicyFeed, RandomPolicy

__all__ = [
    "DESCRIPTIONS",
    "ORIGIN",
    "POLICIES",
    "Policy",
    "PolicyFeed",
    "RandomPolicy",
    "make_policy",
]


def _fusion(name: str) -> Callable[..., Policy]:
    def make(**kwargs: Any) -> Policy:
        return make_fusion_policy(name, **kwargs)

    return make


def _learned(algo: str) -> Callable[..., Policy]:
    def make(**kwargs: Any) -> Policy:
        return LearnedPolicy(algo, **kwargs)

    return make


POLICIES: dict[str, Callable[..., Policy]] = {
    "random": RandomPolicy,
    "dwa": _fusion("dwa"),
    "idwa": _fusion("idwa"),
    "iacodwa": _fusion("iacodwa"),
    "iacodwa-plus": _fusion("iacodwa-plus"),
    "acodwa": _fusion("acodwa"),
    "astar-dwa": _fusion("astar-dwa"),
    "theta-dwa": _fusion("theta-dwa"),
    "ppo": _learned("ppo"),
    "sac": _learned("sac"),
    "recurrent-ppo": _learned("recurrent-ppo"),
    "ppo-guided": GuidedPolicy,
}

DESCRIPTIONS: dict[str, str] = {
    "random": "uniform random actions",
    "dwa": "the article's traditional DWA (Eq. 23), straight to the goal",
    "idwa": "the article's improved DWA (Eq. 26), straight to the goal",
    "iacodwa": "the article's IACO-DWA as published: IACO's key nodes tracked by the IDWA",
    "iacodwa-plus": "ours: the article's IACO-DWA with our refinements (docs/DWA.md)",
    "acodwa": "stand-in for the article's [35]: traditional ACO + DWA, [35]'s weights",
    "astar-dwa": "ours: A* + key nodes, tracked by the IDWA with our refinements",
    "theta-dwa": "ours: Theta*, tracked by the IDWA with our refinements",
    "ppo": "ours: a PPO model (--model; default: the shipped planners/models/ppo)",
    "sac": "ours: a SAC model (--model; default: the shipped planners/models/sac)",
    "recurrent-ppo": "ours: a RecurrentPPO (LSTM) model, reactive with memory (--model; none"
    " shipped)",
    "ppo-guided": "ours: a PPO local planner fed the next waypoints of an A* path on the reset"
    " map (--model; default: the shipped planners/models/ppo-guided)",
}


def make_policy(name: str, **kwargs: Any) -> Policy:
    """A policy by registry name; an unknown name lists the valid ones."""
    reject_unknown("make_policy", [name], POLICIES, what="policy")
    return POLICIES[name](**kwargs)


#: Whose each policy is, for legends and tables: the article's method, ours, or a stand-in.
ORIGIN: dict[str, str] = {
    "random": "baseline",
    "dwa": "article",
    "idwa": "article",
    "iacodwa": "article",
    "iacodwa-plus": "ours",
    "acodwa": "stand-in for [35]",
    "astar-dwa": "ours",
    "theta-dwa": "ours",
    "ppo": "ours",
    "sac": "ours",
    "recurrent-ppo": "ours",
    "ppo-guided": "ours",
}
