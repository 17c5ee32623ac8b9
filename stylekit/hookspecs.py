"""Hook specifications: one registration hook, then one hook per pipeline stage, in order.

Algorithms are *not* hook implementations.  A plugin registers named
:class:`~stylekit.registry.Algorithm` records through :func:`stylekit_register_algorithms`;
the per-stage hooks below are implemented by stylekit's core dispatcher
(:mod:`stylekit.dispatch`, ``trylast``), which calls exactly the algorithms the style
selected.  Other plugins implement the stage hooks only as *wrappers*
(``@hookimpl(wrapper=True)``) for cross-cutting concerns: timing (``--profile``), stage
dumps (``--dump``), caching.  A plugin may also implement a stage hook directly to replace
the dispatcher for that stage; its non-None result then wins.

The pipeline calls each stage hook once per frame.  A stage that needs another stage's
work on its own input calls that stage's hook again through
:func:`stylekit.dispatch.run_stage`: the built-in regions run the contour generators
silhouette, border, material and intersection (the line stages' curves are reused when
they already ran them) and ``exact`` visibility on their boundary curves, so wrappers and
replacements see those runs too (:func:`stylekit.dispatch.asked_by` names the asking
stage: ``"regions"``).

Every stage hook takes ``ctx`` (:class:`stylekit.pipeline.FrameContext`: the scene, the
checked style, the registry, tolerances, seeded random generators, and ``ctx.stages``:
every earlier stage's output by stage name, so a later stage or a plugin can read, say,
the visible pieces before clean-up moved any point) and ``choices``
(a tuple of :class:`stylekit.model.style.Choice`: algorithm name and resolved parameters, in
the style's order; empty when the style selects nothing for the stage, in which case the
stage passes its input through unchanged).

Units: world positions and depths are in the mesh's world units, screen positions and
lengths in pixels (origin top-left, y down), angles in degrees in parameters.

Attributes follow the schema of :mod:`stylekit.model.attributes`: an algorithm's output has its
input's attributes plus those its ``Algorithm.adds`` names, no others (the dispatcher
checks it), and new points get every attribute by its declared rule
(:func:`stylekit.model.attributes.interpolate`).  Back-references stay true after every stage:
a point with ``face >= 0`` lies on that face at ``bary``, on ``face2``, on ``edge`` at
``t``, at ``vertex`` (:func:`stylekit.geometry.surface.back_reference_errors`).
"""
from __future__ import annotations

import pluggy

hookspec = pluggy.HookspecMarker("stylekit")


# -- registration -------------------------------------------------------------------------

@hookspec
def stylekit_register_algorithms():
    """Return the algorithms this plugin provides (and, declared on them, the curve kinds
    it adds).

    :returns: a list of :class:`stylekit.registry.Algorithm`; each has a stage, a name
        unique within that stage, a callable ``fn(ctx, data, **params)``, typed
        :class:`~stylekit.registry.Param` declarations (name, type, unit, default, range)
        and a doc string.  A name registered twice is an error naming both plugins.  An
        algorithm that makes a new kind of curve declares it,
        ``Algorithm(kinds=(Kind("ridge", "doc"),))`` with :class:`stylekit.model.kinds.Kind`:
        a lowercase hyphenated name that is not a built-in kind nor another plugin's, at
        most ``MAX_KINDS`` (31, the int32 ``nature`` bitmask) kinds in all.  The built-in
        kinds keep their indices; the loaded plugins' kinds follow, sorted by name, so
        ``kind_curve_attrs("ridge", mesh)`` and ``KINDS`` work in any stage (outside
        one, read ``registry.kinds``).  Styles may select the kind (``kind in {ridge}``)
        while the plugin is loaded, and its paths are tagged ``data-kind="ridge"``.  Any
        fault takes the whole plugin out: an installed plugin is listed broken with the
        reason, a ``--plugin`` one is an error.
    Call: once per plugin manager, when the registry is built; all results collected.

    .. versionadded:: 0.1
    """


# -- stage 1: contours --------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_contours(ctx, choices):
    """Extract candidate contour curves from the scene's meshes (stage 1).

    :param ctx: the frame context; reads ``ctx.scene`` (combined mesh, camera, lights).
    :param choices: the contour generators to run, *all* of them, in order.
    :returns: one :class:`~stylekit.model.curves.Curves` with every generator's curves joined.
        Each point has ``face``, ``face2``, ``edge``, ``t``, ``vertex`` and ``bary``
        back-references (see :mod:`stylekit.model.attributes`), and, added by the dispatcher
        after the generators ran, ``screen`` (N, 2) px, ``depth`` (N,) world units and
        ``node`` (N,): the curve-graph node of each curve end (its mesh vertex, or its
        exact position's id), carried to chaining.  Each
        curve has ``kind`` and ``nature``; a mesh edge found by several generators (a cube
        edge is a silhouette and a crease) is kept once, with every kind in ``nature``.
    Call: once per frame by :func:`stylekit.pipeline.render_frame`, and again for each
    generator a later stage asks for (:func:`stylekit.dispatch.run_stage`); first result wins;
    wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 2: visibility ------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_visibility(ctx, curves, choices):
    """Keep the visible parts of the candidate curves (stage 2).

    :param ctx: the frame context (camera, ray-casting BVH through ``ctx.scene``).
    :param curves: stage 1 output; reads ``screen`` (N, 2) px, ``depth`` (N,) world units,
        ``face``/``face2`` (N,) global face ids.
    :param choices: at most one visibility algorithm.
    :returns: the visible pieces as new Curves, split where visibility changes (the split
        point is refined along the curve to a small fraction of a pixel), with
        ``visibility`` (N,) float in [0, 1] added; all other attributes interpolated by the
        schema (back-references located on the mesh); a cut point is a new ``node``.
    Call: once per frame, and again for other input a later stage asks for
    (:func:`stylekit.dispatch.run_stage`: the regions' boundary curves, ``exact``);
    first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 3: cleanup ---------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_cleanup(ctx, curves, choices):
    """Simplify visible curves: merge near curves, remove switchbacks, small loops and short
    edges (stage 3, ribbons paper section 3.1).

    :param ctx: the frame context.
    :param curves: stage 2 output (visible pieces with ``screen`` px and ``depth`` world).
    :param choices: at most one cleanup algorithm.
    :returns: Curves with the same attribute set.
    Call: once per frame; first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 4: chaining --------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_chaining(ctx, curves, choices):
    """Join pieces into strokes and split strokes at sharp angles (stage 4).

    :param ctx: the frame context.
    :param curves: stage 3 output; pieces whose ends carry the same ``node`` and that have
        the same kind are joined.
    :param choices: at most one chaining algorithm.
    :returns: Curves, one per stroke, with ``closed`` (C,) bool per curve.
    Call: once per frame; first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 5: orientation -----------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_orientation(ctx, curves, choices):
    """Give every curve point a 2D normal pointing to one side of the curve (stage 5).

    :param ctx: the frame context; ``ctx.previous`` holds the previous frame's result for
        temporal coherence when rendering a sequence.
    :param curves: stage 4 output.
    :param choices: at most one orientation algorithm.
    :returns: Curves with ``normal`` (N, 2) unit vectors in screen space (y down) and
        ``normal_probability`` (N,) in [0, 1].
    Call: once per frame; first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 6: trimming --------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_trimming(ctx, curves, choices):
    """Trim one-sided ribbon offsets: medial axis, depth, T-junctions (stage 6).

    :param ctx: the frame context.
    :param curves: stage 5 output (with ``normal``).
    :param choices: the trimming algorithms to apply, at most one per name, in order.
    :returns: Curves with per-point ribbon widths limited where ribbons would overlap.
    Call: once per frame; first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 7: regions ---------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_regions(ctx, curves, choices):
    """Build the planar map of the visible curve arrangement and classify its regions
    (stage 7: lit bands, self-shaded, cast shadow, specular, background).

    :param ctx: the frame context (lights through ``ctx.scene``; the style's regions block,
        bands and specular threshold, through ``ctx.style.regions``).
    :param curves: stage 6 output (the drawn lines).  A regions algorithm builds the curves
        that bound regions itself: the built-in ones run contour generators and ``exact``
        visibility on them through :func:`stylekit.dispatch.run_stage`, and read no
        earlier stage's output from ``ctx.stages``.
    :param choices: at most one regions algorithm (a style with a regions block and no
        choice gets ``raycast``).
    :returns: a :class:`stylekit.model.regions.Regions` (non-overlapping polygons in px, each
        with a class -- ``lit``/``lit-N``/``shaded``/``shadow``/``specular``/``background``
        --, a material, a depth in world units and the ids of its bounding curves), or
        None when the style draws no regions.
    Call: once per frame; first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 8a: stylize --------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_stylize(ctx, curves, regions, choices):
    """Evaluate the style's layers into drawing primitives (stage 8, first half).

    :param ctx: the frame context; reads ``ctx.style.layers``.
    :param curves: stage 6 output.
    :param regions: stage 7 output or None.
    :param choices: exactly one stylize algorithm.
    :returns: a :class:`stylekit.model.drawing.Drawing`: layers in drawing order, each a list of
        primitives with screen coordinates in px, a ``data-kind`` tag and paint.
    Call: once per frame; first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """


# -- stage 8b: emit -----------------------------------------------------------------------

@hookspec(firstresult=True)
def stylekit_run_emit(ctx, drawing, choices):
    """Serialise the drawing (stage 8, second half).

    :param ctx: the frame context (image size from ``ctx.scene.camera``).
    :param drawing: stage 8a output.
    :param choices: exactly one emit algorithm.
    :returns: the document as ``str`` (SVG text for the built-in ``svg``); the same inputs
        must give the same string, byte for byte.
    Call: once per frame; first result wins; wrappers allowed.

    .. versionadded:: 0.1
    """
