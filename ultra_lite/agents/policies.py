"""One way to build a policy network from its spec: :func:`make_policy` and :func:`policy_spec`.

A spec is a JSON-able dict, ``{"policy": "hierarchical" | "flat" | "handwritten", **every constructor argument
but the generator}`` (``HierarchicalPolicy.init_args``, ``FlatLSTMPolicy.init_args``), so that a
checkpoint's sidecar rebuilds exactly the network that was saved. Every place that builds the
learner's networks goes through :func:`make_policy`: Algorithm 1's learner
(``algos.ultra.make_learner``), the baselines' (``algos.baselines.make_hierarchical``), the
meta-testing policy of a job (``experiments.methods.make_policy``) and a saved policy
(``algos.transfer.build_policy``).
"""

from __future__ import annotations

import torch

from ultra_lite.agents.flat import FlatLSTMPolicy
from ultra_lite.agents.hierarchical import HierarchicalPolicy
from ultra_lite.agents.skills import HandwrittenSkillsPolicy

POLICIES = {"hierarchical": HierarchicalPolicy, "flat": FlatLSTMPolicy, "handwritten": HandwrittenSkillsPolicy}
"""Spec ``"policy"`` -> the network class (``handwritten``: the kit's master over the hand-written
skills of ``agents.skills``, which read the env's true state)."""


def policy_spec_for(kind: str, **kwargs) -> dict:
    """The spec of a ``kind`` policy with these constructor arguments (the rest at their defaults
    are filled in when it is built; :func:`policy_spec` of the result records them all)."""
    if kind not in POLICIES:
        raise ValueError(f"policy={kind!r}: expected one of {', '.join(POLICIES)}")
    return {"policy": kind, **kwargs}


def _constructor_args(spec: dict) -> dict:
    args = {k: v for k, v in spec.items() if k != "policy"}
    if "image_size" in args:  # sidecars before commit fecc14b recorded one square image size
        s = args.pop("image_size")
        args.setdefault("height", s)
        args.setdefault("width", s)
    if args.get("goal", "image") != "vector":
        args["goal_dim"] = None  # an image goal's dimension is the features'
    return args


SIZE_LIMITS = {"num_options": 32, "option_len": 100, "height": 256, "width": 256, "goal_dim": 4096,
               "feature_dim": 4096, "hidden": 4096, "master_hidden": 4096, "sub_hidden": 4096, "goal_embed": 4096}
"""The largest value each size argument of a policy spec may take (a spec read from a sidecar is
checked before any memory is allocated: a hand-edited one could ask for hundreds of GB)."""


def check_spec_sizes(spec: dict) -> None:
    """``ValueError`` naming the argument and its value when a size of ``spec`` is not a whole
    number from 1 to its :data:`SIZE_LIMITS` entry."""
    for name, v in _constructor_args(spec).items():
        if name in SIZE_LIMITS and v is not None and (not isinstance(v, int) or isinstance(v, bool)
                                                      or not 1 <= v <= SIZE_LIMITS[name]):
            raise ValueError(f"policy spec: {name}={v!r} must be a whole number from 1 to {SIZE_LIMITS[name]}")


def make_policy(spec: dict, generator: torch.Generator | None = None):
    """The network ``spec`` describes, initialised from ``generator`` (weights to be trained, or
    loaded). An unknown kind or argument, or a size beyond :data:`SIZE_LIMITS`, is a
    ``ValueError`` naming it."""
    if not isinstance(spec, dict):
        raise ValueError(f"policy spec {spec!r}: expected an object with a 'policy' kind")
    kind = spec.get("policy")
    if kind not in POLICIES:
        raise ValueError(f"policy spec {spec}: unknown policy kind {kind!r}; expected one of {', '.join(POLICIES)}")
    check_spec_sizes(spec)
    try:
        return POLICIES[kind](**_constructor_args(spec), generator=generator)
    except TypeError as e:
        raise ValueError(f"policy spec {spec}: {e}") from None


def policy_spec(policy) -> dict:
    """The spec that rebuilds ``policy`` (before loading its state dict): its constructor
    arguments, with the goal it has now (``reset_master`` may have given it another)."""
    # the exact class first: a subclass (the hand-written skills' policy) is a kind of its own
    kind = next((k for k, cls in POLICIES.items() if type(policy) is cls), None) or next(
        (k for k, cls in POLICIES.items() if isinstance(policy, cls)), None)
    if kind is None:
        raise ValueError(f"{type(policy).__name__}: not a policy network make_policy builds")
    spec = {"policy": kind, **policy.init_args, "goal": policy.goal}
    spec["goal_dim"] = int(policy.phi.goal_dim) if policy.goal == "vector" else None
    return spec
