"""ultra_lite.viz — the paper's figures (matplotlib) and a 3D trajectory viewer (viser).

* :mod:`ultra_lite.viz.loaders`: episode records, generator tasks and runner jobs from files.
* :mod:`ultra_lite.viz.scene_drawing`: ``draw_scene``, ``plot_trajectories``, ``plot_curriculum``
  (Figure 2), ``plot_episode_strip``.
* :mod:`ultra_lite.viz.subpolicies`: ``plot_subpolicy_grid`` / ``plot_action_distributions`` /
  ``subpolicy_consistency`` (Figure 4).
* :mod:`ultra_lite.viz.plots`: ``plot_learning_curves`` (Figure 3), ``plot_k_sweep`` (Figure 5),
  ``plot_paired_differences`` (settings against a null, ``ultra-lite targets --plot``).
* :mod:`ultra_lite.viz.common`: colours, ``NotebookFigure``, ``save_figure``.
* :mod:`ultra_lite.viz.diagrams`: the notebooks' explanatory diagrams.
* :mod:`ultra_lite.viz.run_figures`: ``make_figures(run_dir, out_dir)``, every figure a real run
  directory's records (``ultra_lite.records``) allow: ``ultra-lite figures`` and the README pictures.
* :mod:`ultra_lite.viz.viewer`: ``show(scene, records, tasks) -> ViewerHandle``.
* The ``view`` and ``figures`` sub-commands are :mod:`ultra_lite.cli.viz`.

The viewer module imports viser; it is loaded lazily (``ultra_lite.viz.show``) so figures do not
pay for it.
"""

from .common import save_figure
from .loaders import as_tasks, load_jobs, load_records, load_tasks
from .plots import plot_k_sweep, plot_learning_curves, plot_paired_differences
from .scene_drawing import plot_curriculum, plot_episode_strip, plot_trajectories
from .subpolicies import plot_action_distributions, plot_subpolicy_grid, subpolicy_consistency

__all__ = [
    "as_tasks",
    "load_jobs",
    "load_records",
    "load_tasks",
    "plot_action_distributions",
    "plot_curriculum",
    "plot_episode_strip",
    "plot_k_sweep",
    "plot_learning_curves",
    "plot_paired_differences",
    "plot_subpolicy_grid",
    "plot_trajectories",
    "save_figure",
    "show",
    "subpolicy_consistency",
]


def show(*args, **kwargs):
    """:func:`ultra_lite.viz.viewer.show` (imported on first use)."""
    from .viewer import show as _show

    return _show(*args, **kwargs)
