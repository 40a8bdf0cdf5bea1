"""ultra_lite.render: the raster camera, the pose-image cache and the top-down map."""

from .cache import DEFAULT_MAX_BYTES, PoseImageCache
from .camera import DEFAULT_PALETTE, PALETTES, Camera, Palette
from .topdown import OPTION_COLORS, WorldToPixel, draw_topdown, world_to_pixel

__all__ = [
    "Camera",
    "Palette",
    "PALETTES",
    "DEFAULT_PALETTE",
    "PoseImageCache",
    "DEFAULT_MAX_BYTES",
    "draw_topdown",
    "world_to_pixel",
    "WorldToPixel",
    "OPTION_COLORS",
]
