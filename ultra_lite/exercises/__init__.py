"""The course's exercises: the budget switch and one visible ``check_...()`` per exercise.

A notebook's exercise is a stub function (``# YOUR CODE HERE``); the cell after it calls its
check, which runs the function on fixed inputs and compares the answers with the reference
solution's outputs for those inputs (:mod:`ultra_lite.exercises.reference`: recorded values; the
solutions themselves live outside the package, in the instructor's ``instructor/solutions/``).
A check returns a :class:`CheckResult` that is truthy only when solved, and never raises on an
unanswered stub (unless ``ULTRA_LITE_STRICT_CHECKS=1``), so a student notebook always runs top to
bottom. The checks are feedback; the grade comes from the hidden tests (``instructor/hidden/``),
run by ``python -m instructor grade`` outside the student's kernel.

``tests/test_exercises.py`` proves both sides for every exercise: the notebook's stub fails its
check, the reference solution passes it.
"""

from ultra_lite.exercises.budget import BUDGET_ENV, Budget, budget
from ultra_lite.exercises.grading import STRICT_ENV, CheckResult, Grader
from ultra_lite.exercises.nb01 import (
    check_apply_action,
    check_pose_from_index,
    check_run_random_episodes,
    check_turns_to_face,
)
from ultra_lite.exercises.nb02 import (
    check_bfs_distances,
    check_episode_L,
    check_spl_of_detour_agent,
    check_spl_percent,
)
from ultra_lite.exercises.nb03 import (
    check_best_distance_linear,
    check_diversity_term,
    check_eq3_reward,
    check_generator_loss,
    check_interpretation,
    check_learner_reach,
    check_preferred_distance,
)
from ultra_lite.exercises.nb04 import (
    check_decision_mask,
    check_decisions_in_episode,
    check_option_advantage,
    check_option_return,
    check_route,
)
from ultra_lite.exercises.nb04b import check_actor_critic_loss, check_gae_by_hand, check_gae_constant_delta
from ultra_lite.exercises.nb05 import (
    check_adapt_copy,
    check_fomaml_gradient,
    check_reptile_batched,
    check_reptile_effective_step,
    check_reptile_update,
)
from ultra_lite.exercises.nb06 import (
    check_curriculum_slope,
    check_frames_per_task,
    check_generator_returns,
    check_indifferent_success,
    check_toy_run_task,
)
from ultra_lite.exercises.nb07 import (
    check_expected_best_of_two,
    check_master_scalars,
    check_nearest_targets,
    check_select_best,
    check_toy_transfer,
)
from ultra_lite.exercises.nb08 import (
    check_mean_ci95,
    check_ranking,
    check_relative_gain_percent,
    check_seeds_needed,
    check_welch_t,
)
from ultra_lite.exercises.nb09 import (
    check_min_seeds_sign_flip,
    check_paired_difference,
    check_removal_costs,
    check_sign_flip_p,
)
from ultra_lite.exercises.nb10 import (
    check_action_distribution,
    check_consistency,
    check_jensen_shannon,
    check_jsd_point_vs_uniform,
    check_run_subpolicy,
)
from ultra_lite.exercises.nb11 import (
    check_metres_ahead,
    check_path_length_m,
    check_record_from_actions,
)
from ultra_lite.exercises.nb12 import check_break_even, check_disagreeing, check_done_bias

__all__ = [
    "BUDGET_ENV",
    "Budget",
    "CheckResult",
    "Grader",
    "STRICT_ENV",
    "budget",
    "check_action_distribution",
    "check_actor_critic_loss",
    "check_adapt_copy",
    "check_apply_action",
    "check_best_distance_linear",
    "check_bfs_distances",
    "check_break_even",
    "check_consistency",
    "check_curriculum_slope",
    "check_decision_mask",
    "check_decisions_in_episode",
    "check_disagreeing",
    "check_diversity_term",
    "check_done_bias",
    "check_episode_L",
    "check_eq3_reward",
    "check_expected_best_of_two",
    "check_fomaml_gradient",
    "check_frames_per_task",
    "check_gae_by_hand",
    "check_gae_constant_delta",
    "check_generator_loss",
    "check_generator_returns",
    "check_indifferent_success",
    "check_interpretation",
    "check_jensen_shannon",
    "check_jsd_point_vs_uniform",
    "check_learner_reach",
    "check_mean_ci95",
    "check_metres_ahead",
    "check_min_seeds_sign_flip",
    "check_nearest_targets",
    "check_option_advantage",
    "check_option_return",
    "check_paired_difference",
    "check_path_length_m",
    "check_pose_from_index",
    "check_preferred_distance",
    "check_ranking",
    "check_record_from_actions",
    "check_relative_gain_percent",
    "check_removal_costs",
    "check_reptile_batched",
    "check_reptile_effective_step",
    "check_reptile_update",
    "check_route",
    "check_run_random_episodes",
    "check_run_subpolicy",
    "check_seeds_needed",
    "check_select_best",
    "check_sign_flip_p",
    "check_spl_of_detour_agent",
    "check_spl_percent",
    "check_toy_run_task",
    "check_toy_transfer",
    "check_master_scalars",
    "check_turns_to_face",
    "check_welch_t",
]
