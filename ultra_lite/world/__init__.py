"""ultra_lite.world: scenes, the pymunk world, the pose lattice and graph, visibility, splits.

The bottom layer of the kit (docs/design.md, "The world"); it imports nothing else from ultra_lite.
"""

from .graph import PoseGraph, pose_graph
from .lattice import (
    CAMERA_HEIGHT,
    FOV_DEG,
    GRID,
    HEADING_STEPS,
    HORIZONS_DEG,
    NUM_ACTIONS,
    NUM_HEADINGS,
    VISIBILITY_DISTANCE,
    Action,
    LatticePose,
    PoseError,
    apply_action_kinematics,
    from_lattice,
    to_lattice,
)
from .physics import AGENT_RADIUS, World
from .scene import (
    ALL_TARGETS,
    APARTMENT,
    CATEGORIES,
    SCENES_DIR,
    TARGETS,
    Box,
    Room,
    Scene,
    SceneError,
    load_scene,
    load_scene_file,
    scene_from_dict,
    scene_ids,
)
from .splits import SPLIT_NAMES, SplitError, load_splits, split_scenes
from .visibility import visibility_table, visible_instances

# The scene generator is imported on first use: ``python -m ultra_lite.world.scene_generator``
# must not find it already imported by the package (runpy warns), and loading a scene never needs it.
_GENERATOR_NAMES = ("CLASS_COLORS", "FURNITURE_COLORS", "generate_apartment", "generate_scene", "write_all")


def __getattr__(name: str):
    if name in _GENERATOR_NAMES:
        from . import scene_generator

        return getattr(scene_generator, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AGENT_RADIUS",
    "ALL_TARGETS",
    "APARTMENT",
    "CAMERA_HEIGHT",
    "CATEGORIES",
    "CLASS_COLORS",
    "FOV_DEG",
    "FURNITURE_COLORS",
    "GRID",
    "HEADING_STEPS",
    "HORIZONS_DEG",
    "NUM_ACTIONS",
    "NUM_HEADINGS",
    "SCENES_DIR",
    "SPLIT_NAMES",
    "TARGETS",
    "VISIBILITY_DISTANCE",
    "Action",
    "Box",
    "LatticePose",
    "PoseError",
    "PoseGraph",
    "Room",
    "Scene",
    "SceneError",
    "SplitError",
    "World",
    "apply_action_kinematics",
    "from_lattice",
    "generate_apartment",
    "generate_scene",
    "load_scene",
    "load_scene_file",
    "load_splits",
    "pose_graph",
    "scene_from_dict",
    "scene_ids",
    "split_scenes",
    "to_lattice",
    "visibility_table",
    "visible_instances",
    "write_all",
]
