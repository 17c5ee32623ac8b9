"""stylekit: stylized 2D vector art (SVG) from 3D triangle meshes.

The library API: :func:`render` (``stylekit render`` as a function), :class:`Camera`,
:class:`RenderResult`, :func:`load` (a mesh file into a list of Mesh), and
:class:`RenderJob` / :func:`render_job` to render on any process pool, :func:`batch` for a
whole model library, :func:`animate` for a mesh sequence or a moving model, :func:`watch`
for a live style editor in the browser.

Plugin authors need only :data:`hookimpl` and the descriptors in :mod:`stylekit.registry`.
Heavy modules (numpy geometry, embree, svgwrite) are imported by the commands that need
them, and the API names above on first use (PEP 562), so ``import stylekit`` stays cheap:
the command's start-up time is a product target.
"""
import importlib

import pluggy

__version__ = "0.1.0"

#: Marker for hook implementations: ``@stylekit.hookimpl def stylekit_register_algorithms()``.
hookimpl = pluggy.HookimplMarker("stylekit")

#: Lazily imported public names -> the module that defines them.
_LAZY = {
    "render": "stylekit.api",
    "RenderResult": "stylekit.api",
    "load": "stylekit.build",
    "Camera": "stylekit.model.camera",
    "RenderJob": "stylekit.jobs",
    "render_job": "stylekit.jobs",
    "batch": "stylekit.batching",
    "BatchReport": "stylekit.batching",
    "animate": "stylekit.animation",
    "AnimationResult": "stylekit.animation",
    "watch": "stylekit.live",
    "Watch": "stylekit.live",
}

__all__ = ["__version__", "hookimpl", *_LAZY]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stylekit' has no attribute '{name}'")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list:
    return sorted(set(globals()) | set(_LAZY))
