"""Hand-written skills: the ceiling of the frozen-option design (beyond the paper).

ULTRA's meta-testing freezes θ, the K sub-policies, and trains only a new master φ that picks
one of them every N steps and issues Done. How well can that design do with *good* skills? This
module gives the answer's upper bound: K = 7 scripted sub-policies, frozen, under the kit's
ordinary master (:class:`~ultra_lite.agents.hierarchical.MasterPolicy`: the same φ, N, Done head
and meta-test training as ULTRA's frozen θ).

**They read the env's true state, which no learner does.** Every learned sub-policy sees only the
frozen features of its view; these skills read two facts about the pose instead: whether MoveAhead
is blocked there, and the camera's horizon (``obs["privileged_blocked"]``,
``obs["privileged_horizon"]``, which the batched envs add only when made with ``privileged=True``,
``envs.scene_cache.SceneTable.privileged``). The master still sees only the features and the goal,
as every master does. So the row measures what the frozen-option design reaches with skills that
never bump into walls and never lose the level horizon, not what any learner can learn.

The seven skills (:data:`SKILLS`; index k is option k)
------------------------------------------------------
=================  ==============================================================================
``forward_left``   MoveAhead, or RotateLeft where MoveAhead is blocked
``forward_right``  MoveAhead, or RotateRight where MoveAhead is blocked
``rotate_left``    RotateLeft
``rotate_right``   RotateRight
``glance_down``    LookDown where the camera is level or up, LookUp where it is down: from level
                   it looks down and back (down, level, down, level, ...), so after every second
                   step, and at the end of an option of even N (the kit's N = 4), it is level
``glance_up``      the mirror: LookUp where level or down, LookDown where up
``wander``         a uniformly random one of MoveAhead, RotateLeft, RotateRight (MoveAhead left
                   out where it is blocked); no looks, so the horizon stays as it is
=================  ==============================================================================

**The blind variant** (``reads_walls=False``; the row "Hand-written skills, blind (frozen)"): the
same seven skills with the blocked flag always read as 0, so ``forward_left`` and ``forward_right``
are MoveAhead alone and the wander may walk into a wall, as a learned sub-policy that sees only its
view's features may. The horizon read stays: the glances still return to level, which a
sub-policy could do by counting its own looks. The gap between the two rows is what the read of
the walls buys the frozen-option design.

Every episode starts level and, with N even, every skill leaves the camera level at the end of
its option, so every option starts level (an option cut short ends its episode). A deterministic
skill's move has logit 0 and the other four ``-SKILL_LOGIT_GAP`` (30): the Gumbel-max draw of
``HierarchicalPolicy.act_step`` (whose noise spans less than 20) always picks it, and its
log-probability stays finite (about -4e-13). The wander's moves are drawn by that same Gumbel-max
draw from the generator the policy acts with (the run's seeded stream), never from global state:
the same seed gives the same walk.

Shapes: :class:`ScriptedSkills` reads ``flags (B, 2) float`` = [MoveAhead blocked (0 or 1), sign of
the horizon (-1 up, 0 level, +1 down)] (:meth:`HandwrittenSkillsPolicy.subpolicy_input`) and gives
``(B, K, 5)`` move logits, as :class:`~ultra_lite.agents.hierarchical.SubPolicies` does from the
features. It has no parameters: θ is empty, and meta-testing trains φ alone.
"""

from __future__ import annotations

import torch
from torch import nn

from ultra_lite.agents.core import NUM_MOVES
from ultra_lite.agents.hierarchical import HierarchicalPolicy
from ultra_lite.world.lattice import Action

SKILLS = ("forward_left", "forward_right", "rotate_left", "rotate_right", "glance_down", "glance_up", "wander")
"""The hand-written skills, in option order (module docstring)."""
SKILL_LOGIT_GAP = 30.0
"""How far below the chosen move a deterministic skill puts the other four logits."""
PRIVILEGED_KEYS = ("privileged_blocked", "privileged_horizon")
"""The observation keys the skills read (``envs.batched``: ``privileged=True``)."""

_AHEAD, _LEFT, _RIGHT = int(Action.MoveAhead), int(Action.RotateLeft), int(Action.RotateRight)
_UP, _DOWN = int(Action.LookUp), int(Action.LookDown)


class ScriptedSkills(nn.Module):
    """The hand-written skills as sub-policies: ``forward(flags (B, 2)) -> (B, K, 5)`` move logits,
    ``selected(flags, option)`` the skill in control ``(B, 5)`` (module docstring). No parameters."""

    def __init__(self, skills=SKILLS):
        super().__init__()
        skills = tuple(skills)
        unknown = [s for s in skills if s not in SKILLS]
        if unknown or not skills:
            raise ValueError(f"skills={list(skills)}: {unknown or 'none given'}; expected names from {', '.join(SKILLS)}")
        self.skills, self.num_options, self.num_actions = skills, len(skills), NUM_MOVES

    def reset_parameters(self, generator: torch.Generator) -> None:
        """Nothing to initialise (the skills are fixed)."""

    def forward(self, flags: torch.Tensor) -> torch.Tensor:
        if flags.dim() != 2 or flags.shape[1] != 2:
            raise ValueError(f"ScriptedSkills reads (B, 2) flags [blocked, horizon sign], got shape {tuple(flags.shape)}: "
                             "pass HandwrittenSkillsPolicy.subpolicy_input(obs, x), not the features")
        B = flags.shape[0]
        blocked, horizon = flags[:, 0] > 0.5, flags[:, 1]
        pick = {
            "forward_left": torch.where(blocked, _LEFT, _AHEAD),
            "forward_right": torch.where(blocked, _RIGHT, _AHEAD),
            "rotate_left": torch.full((B,), _LEFT),
            "rotate_right": torch.full((B,), _RIGHT),
            "glance_down": torch.where(horizon > 0, _UP, _DOWN),
            "glance_up": torch.where(horizon < 0, _DOWN, _UP),
        }
        logits = torch.full((B, self.num_options, NUM_MOVES), -SKILL_LOGIT_GAP)
        for k, name in enumerate(self.skills):
            if name == "wander":
                logits[:, k, [_AHEAD, _LEFT, _RIGHT]] = 0.0
                logits[:, k, _AHEAD] = torch.where(blocked, -SKILL_LOGIT_GAP, 0.0)
            else:
                logits[torch.arange(B), k, pick[name]] = 0.0
        return logits

    def selected(self, flags: torch.Tensor, option: torch.Tensor) -> torch.Tensor:
        """The logits of skill ``option[b]`` for each row: ``(B, 2), (B,) -> (B, 5)``."""
        return self.forward(flags)[torch.arange(flags.shape[0]), option]

    selected_grouped = selected
    """The same (``HierarchicalPolicy.step_terms`` calls it on a rollout's T·B rows)."""


def privileged_flags(obs: dict) -> torch.Tensor:
    """``(B, 2) float32`` [MoveAhead blocked, sign of the horizon] from ``obs``; a ``KeyError``
    saying how to get the keys when the env was made without them."""
    missing = [k for k in PRIVILEGED_KEYS if k not in obs]
    if missing:
        raise KeyError(f"the hand-written skills read obs{missing} (the env's true state) but the observation has "
                       f"only {sorted(obs)}: create the env with privileged=True")
    blocked = torch.as_tensor(obs["privileged_blocked"]).float()
    horizon = torch.sign(torch.as_tensor(obs["privileged_horizon"])).float()
    return torch.stack([blocked, horizon], dim=-1)


class HandwrittenSkillsPolicy(HierarchicalPolicy):
    """The hierarchical policy with :class:`ScriptedSkills` as θ: the kit's master φ over the
    hand-written skills, which read the env's true state (module docstring). Every other argument
    is :class:`HierarchicalPolicy`'s; ``num_options`` must be ``len(skills)`` when given.

    ``reads_walls=False`` gives the blind variant (module docstring): MoveAhead is never read as
    blocked. Its spec records ``reads_walls`` only when False, so the sighted row's specs and
    sidecars are those it always had.

    ``privileged = True`` tells meta-testing (``algos.transfer``) to make its envs with
    ``privileged=True``."""

    privileged = True
    """Its envs must add the true-state keys (:data:`PRIVILEGED_KEYS`)."""

    def __init__(self, skills=SKILLS, num_options: int | None = None, reads_walls: bool = True, **kwargs):
        skills = tuple(skills)
        if num_options is not None and num_options != len(skills):
            raise ValueError(f"num_options={num_options}: the hand-written policy has one option per skill "
                             f"({len(skills)}: {', '.join(skills)})")
        if not isinstance(reads_walls, bool):
            raise ValueError(f"reads_walls={reads_walls!r}: expected true or false")
        subs = ScriptedSkills(skills)  # checks the names first
        super().__init__(num_options=len(skills), **kwargs)
        self.theta["subpolicies"] = subs
        self.reads_walls = reads_walls
        self.init_args["skills"] = list(skills)
        if not reads_walls:
            self.init_args["reads_walls"] = False

    def subpolicy_input(self, obs: dict, x: torch.Tensor) -> torch.Tensor:
        """The skills read the env's true state (:func:`privileged_flags`), not the features; the
        blind variant reads MoveAhead as never blocked."""
        flags = privileged_flags(obs)  # a new tensor: the observation is not written
        if not self.reads_walls:
            flags[:, 0] = 0.0
        return flags
