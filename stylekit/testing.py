"""The contract suite for stylekit algorithms, built-in and third-party.

A plugin author's whole test file can be::

    import my_plugin
    from stylekit.testing import contract_tests

    test_contract = contract_tests(my_plugin)

``contract_tests`` returns a pytest test parametrised over every algorithm the plugin
registers and every scene of :data:`SCENES`; each case runs :func:`check_algorithm` and
fails with the list of problems found.  Without pytest, ``check_plugin(my_plugin)`` (or
``check_algorithm(algo)``) returns the same problems as :class:`Problem` records.

What is checked, for each algorithm on each scene (the algorithm's input is what the
built-in pipeline gives that stage on that scene; its parameters are the declared
defaults, plus any ``params`` given):

* ``crash``: an exception that is not a :class:`~stylekit.errors.StylekitError`, in the
  algorithm or, with it in place, in any later stage (a StylekitError such as "needs a
  light" is a message for the user, not a crash);
* ``type``: contours to trimming return :class:`~stylekit.model.curves.Curves`, stylize a
  :class:`~stylekit.model.drawing.Drawing`, emit a ``str``;
* ``shape`` and ``dtype``: ``points`` (N, 3) finite float64, CSR ``offsets`` (C + 1,),
  every per-point array's first dimension N and every per-curve one's C, trailing shape
  and dtype as the schema declares (:func:`stylekit.model.attributes.declared`), ``kind`` an
  index into the registry's kinds (the built-ins and every loaded plugin's) whose bit
  ``nature`` has;
* ``contract``: the dispatcher's own checks (reads present; only the input's attributes
  plus ``adds``, every ``adds`` written);
* ``back-references``: :func:`stylekit.geometry.surface.back_reference_errors` of the
  output, and of the stage's output inside a full render;
* ``projection``: ``screen`` and ``depth`` still the camera's projection of ``points``;
* ``determinism``: the same output twice (pickled bytes), the same SVG bytes from two
  renders of fresh scenes; ``input``: the input left unchanged (stages share it through
  ``ctx.stages``);
* ``pickle``: the output pickles and unpickles to the same bytes;
* ``warning``: no numpy ``RuntimeWarning`` (overflow, invalid value: a bug);
* ``render-job`` (``spawn=True``): a :class:`stylekit.RenderJob` with the algorithm renders
  in a spawned worker process to the same SVG.

The scenes are small (400x300 px) so that the suite over every built-in algorithm takes
seconds: :data:`SCENES` names them, :func:`make_scene` builds one, and the pytest fixtures
below hand them to an author's own tests (``pytest_plugins = ["stylekit.testing"]`` in a
``conftest.py``, or import the fixtures by name).
"""
from __future__ import annotations

import copy
import importlib.util
import pickle
import traceback
import warnings
from dataclasses import dataclass, replace

import numpy as np

from stylekit import hookimpl
from stylekit.stages import CURVE_STAGES

#: Image size of every contract scene, (width, height) px.
SIZE = (400, 300)
#: Every contract scene, by name: ordinary ones, then the degenerate ones.
SCENES = ("sphere", "box", "torus", "tube", "lit", "triangle", "offscreen", "inside_box")
#: The degenerate scenes: one triangle, meshes entirely off-screen (beside the view and
#: behind the camera), the camera inside a closed box.
DEGENERATE_SCENES = ("triangle", "offscreen", "inside_box")
#: Direction towards the light of the ``lit`` scene (the only one with a light).
LIGHT = (-0.45, -0.6, 1.0)

@dataclass(frozen=True)
class Problem:
    """One broken rule.

    :param algorithm: ``"stage/name"``.
    :param scene: a :data:`SCENES` name, or "" for
        problems not tied to a scene (loading).
    :param check: the rule (see the module docstring: ``crash``, ``type``, ``shape``, ...).
    :param message: what is wrong, in one or a few lines.
    """

    algorithm: str
    scene: str
    check: str
    message: str

    def __str__(self) -> str:
        where = f" on {self.scene}" if self.scene else ""
        return f"{self.algorithm}{where} [{self.check}]: {self.message}"


# -- scenes -------------------------------------------------------------------------------

def _trimesh_mesh(name, tm, offset=(0.0, 0.0, 0.0)):
    from stylekit.model.scene import Mesh
    return Mesh(name, np.asarray(tm.vertices, np.float64) + np.asarray(offset, np.float64),
                np.asarray(tm.faces, np.int64))


def _framed(meshes, size, lights=()):
    from stylekit.model.camera import frame_sphere
    from stylekit.model.scene import Light, Scene
    center, radius = Scene(meshes, None).bounding_sphere()
    cam = frame_sphere(center, radius, up=(0.0, 0.0, 1.0), size=size)
    return Scene(meshes, cam, [Light(d) for d in lights])


def make_scene(name: str, size: tuple = SIZE):
    """A fresh :class:`~stylekit.model.scene.Scene` of the contract suite (z up, world units of
    about 1, the default three-quarter view unless said otherwise).

    :param name: one of :data:`SCENES`: ``sphere`` (icosphere, 2 subdivisions), ``box``
        (1 x 0.7 x 0.5, its top face of a second material), ``torus``, ``tube`` (an open
        cylinder: borders), ``lit`` (a ball sunk into a slab, with the light
        :data:`LIGHT`: intersections, shading, a cast shadow), ``triangle`` (one
        triangle), ``offscreen`` (a box beside the view and one behind the camera),
        ``inside_box`` (the camera at the centre of a closed box).
    :param size: (width, height) px.
    """
    import trimesh.creation as tc

    from stylekit.model.camera import Camera
    from stylekit.model.scene import Mesh, Scene
    w, h = size
    if name == "sphere":
        return _framed([_trimesh_mesh("sphere", tc.icosphere(subdivisions=2, radius=1.0))],
                       size)
    if name == "box":
        box = _trimesh_mesh("box", tc.box(extents=(1.0, 0.7, 0.5)))
        top = np.asarray(tc.box(extents=(1.0, 0.7, 0.5)).face_normals)[:, 2] > 0.5
        # a second material on the top face: material edges along its rim
        return _framed([replace(box, face_material=top.astype(np.int32),
                                materials=("side", "top"))], size)
    if name == "torus":
        return _framed([_trimesh_mesh("torus", tc.torus(0.5, 0.15, major_sections=24,
                                                        minor_sections=10))], size)
    if name == "tube":
        tube = tc.cylinder(radius=0.3, height=0.9, sections=20)
        tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.99)  # no caps: borders
        tube.remove_unreferenced_vertices()
        return _framed([_trimesh_mesh("tube", tube)], size)
    if name == "lit":
        slab = _trimesh_mesh("slab", tc.box(extents=(2.4, 2.4, 0.2)), (0.0, 0.0, -0.1))
        ball = _trimesh_mesh("ball", tc.icosphere(subdivisions=2, radius=0.5),
                             (0.0, 0.0, 0.35))
        return _framed([slab, ball], size, lights=(LIGHT,))
    if name == "triangle":
        tri = Mesh("triangle", np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.2]]),
                   np.array([[0, 1, 2]]))
        return _framed([tri], size)
    if name == "offscreen":
        # looking along +y from y = -6: one box far to the right of the image (in front
        # of the camera, projected outside it), one behind the camera
        beside = _trimesh_mesh("beside", tc.box(extents=(1.0, 1.0, 1.0)), (6.0, 0.0, 0.0))
        behind = _trimesh_mesh("behind", tc.box(extents=(1.0, 1.0, 1.0)), (0.0, -12.0, 0.0))
        cam = Camera((0.0, -6.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 35.0, w, h)
        return Scene([beside, behind], cam)
    if name == "inside_box":
        box = _trimesh_mesh("room", tc.box(extents=(4.0, 4.0, 4.0)))
        cam = Camera((0.0, 0.0, 0.0), (1.0, 0.3, 0.2), (0.0, 0.0, 1.0), 60.0, w, h)
        return Scene([box], cam)
    raise ValueError(f"unknown contract scene '{name}' (scenes: {', '.join(SCENES)})")


# -- managers and styles ------------------------------------------------------------------

class _Provider:
    """A plugin object registering the given algorithms (an Algorithm checked on its own)."""

    def __init__(self, name, algorithms):
        self.__name__ = name
        self._algorithms = list(algorithms)

    @hookimpl
    def stylekit_register_algorithms(self):
        # copies: the registry writes each one's source, the caller's records stay as given
        return [replace(a, source="") for a in self._algorithms]


def _as_plugin(obj):
    from stylekit.registry import Algorithm
    if isinstance(obj, Algorithm):
        return _Provider(f"{obj.stage}.{obj.name}", [obj])
    return obj


def manager_for(*plugins):
    """A :class:`~stylekit.manager.Manager` with the built-in algorithms and the given
    plugins: modules or objects with hook implementations, or
    :class:`~stylekit.registry.Algorithm` records.  Entry points are not loaded, so what
    else is installed does not change the result.

    :raises PluginError: a plugin misspells a hook, registers a name twice, or its
        registration fails (given plugins are loaded strictly).
    """
    from stylekit.manager import load_manager
    return load_manager(autoload=False, extra_objects=[_as_plugin(p) for p in plugins])


def plugin_algorithms(plugin, manager=None) -> list:
    """The algorithms ``plugin`` (a module or object with ``stylekit_register_algorithms``)
    registers, as the registry of ``manager`` (default: :func:`manager_for(plugin)
    <manager_for>`) holds them, in stage then name order."""
    manager = manager if manager is not None else manager_for(plugin)
    own = getattr(plugin, "stylekit_register_algorithms", None)
    if own is None:
        return []
    wanted = {(a.stage, a.name) for a in own() or ()}
    return [a for a in manager.registry.all() if (a.stage, a.name) in wanted]


def _base_style(kinds=None):
    """The pipeline that feeds each stage in the suite: every contour kind the scene can
    have, ray visibility, chaining, orientation, one layer drawing every kind (of
    ``kinds``, a registry's; default: the built-ins)."""
    from stylekit.model.curves import BUILTIN_KINDS
    from stylekit.model.style import Choice, Layer, Style, Stroke, default_style
    pipeline = dict(default_style().pipeline)
    pipeline["contours"] = tuple(Choice(n) for n in (
        "silhouette", "crease", "border", "intersection", "smooth_silhouette"))
    return Style("contract", "the contract suite's pipeline", pipeline,
                 (Layer("contract", tuple(kinds if kinds is not None else BUILTIN_KINDS),
                        Stroke("#000000", 1.0)),))


def _lit_contours(registry):
    """The base pipeline's contours and every built-in generator that follows a light
    (``needs_light``), in registration order: the suite's pipeline on a lit scene."""
    from stylekit.model.style import Choice
    lit = [a.name for a in registry.stage("contours").values()
           if a.needs_light and a.source.startswith("built-in")]
    return _base_style().pipeline["contours"] + tuple(Choice(n) for n in lit)


def _written(algo, params: dict) -> dict:
    """``params`` with the values given as a style writes them (``"4px"``) converted, as a
    style's are: units and ranges checked (:func:`stylekit.dsl.load.param_value`)."""
    from stylekit.dsl.load import param_value
    decl = {p.name: p for p in algo.params}
    return {k: param_value(decl[k], v, f"{algo.stage} algorithm '{algo.name}' {k}")
            if isinstance(v, str) and k in decl and decl[k].type in ("float", "int", "bool")
            else v for k, v in params.items()}


def _style_for(manager, scene, algo=None, params=None):
    """The checked suite style for ``scene`` with ``algo`` (and ``params``) as its stage's
    only algorithm."""
    from stylekit.model.style import Choice
    from stylekit.dsl.check import check_style
    st = _base_style(manager.registry.kinds)
    pipeline = dict(st.pipeline)
    if scene.lights:
        pipeline["contours"] = _lit_contours(manager.registry)
    if algo is not None:
        pipeline[algo.stage] = (Choice(algo.name, _written(algo, params or {})),)
    return check_style(replace(st, pipeline=pipeline), manager.registry)


_BASELINES: dict = {}
#: baselines are kept for this many managers (each check of a lone Algorithm makes one)
_MAX_MANAGERS = 4


def _baseline(manager, name, size):
    """(scene, stage outputs) of the suite pipeline on scene ``name``, cached per manager:
    the inputs every algorithm of the scene is called with."""
    from stylekit.pipeline import render_frame
    key = (id(manager), name, tuple(size))
    hit = _BASELINES.get(key)
    if hit is not None and hit[0] is manager:
        return hit[1], hit[2]
    scene = make_scene(name, size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the built-ins' own test suite
        stages = render_frame(scene, _style_for(manager, scene), manager).stages
    owners = list(dict.fromkeys(k[0] for k in _BASELINES))
    if id(manager) not in owners and len(owners) >= _MAX_MANAGERS:
        for k in [k for k in _BASELINES if k[0] == owners[0]]:  # the oldest manager's
            del _BASELINES[k]
    _BASELINES[key] = (manager, scene, stages)
    return scene, stages


# -- checks ---------------------------------------------------------------------------------

def check_curves(curves, scene=None, projected: bool = False, kinds=None,
                 attributes=None) -> list:
    """Problems of one Curves value as ``(check, message)`` pairs (empty when sound).

    :param scene: the Scene it lies on: with it the back-reference invariant is checked.
    :param projected: ``screen`` (px) and ``depth`` (world) must equal the camera's
        projection of ``points`` (every stage after the contours generators).
    :param kinds: the kinds ``kind`` indexes (a registry's ``kinds``, with its plugins'
        kinds); default: those of the running render (:data:`stylekit.model.kinds.KINDS`).
    :param attributes: the plugin attributes the schema has besides the built-ins (a
        registry's ``attributes``); default: those of the running render.
    """
    from stylekit.model.attributes import declared
    from stylekit.model.checks import structure_problems
    from stylekit.model.curves import Curves, active_kinds
    if not isinstance(curves, Curves):
        return [("type", f"expected Curves, got {type(curves).__name__}")]
    out = structure_problems(curves, declared(attributes),
                             kinds if kinds is not None else active_kinds())
    if out:
        return out  # the arrays are malformed: the geometric checks would only fail too
    if scene is not None and len(curves.points):
        out += _surface_problems(curves, scene, projected)
    return out


def _surface_problems(curves, scene, projected: bool) -> list:
    """(check, message) pairs for the back-references on ``scene`` and, when
    ``projected``, for ``screen`` and ``depth`` against the camera's projection."""
    from stylekit.geometry.surface import back_reference_errors
    out = []
    P, n = curves.points, len(curves.points)
    rules = [f"{rule}: {int(wrong.sum())}" for rule, wrong in
             back_reference_errors(curves, scene).items() if wrong.any()]
    if rules:
        out.append(("back-references", f"points not on their {', '.join(rules)} "
                                       f"(of {n})"))
    if projected and ("screen" in curves.attrs or "depth" in curves.attrs):
        screen, depth = scene.camera.project(P)
        for key, want in (("screen", screen), ("depth", depth)):
            have = curves.attrs.get(key)
            if have is None:
                continue
            ok = np.isclose(have, want, rtol=1e-9, atol=1e-6) | \
                (~np.isfinite(want) & ~np.isfinite(have))
            if not ok.all():
                rows = ok.reshape(len(ok), -1).all(axis=1)
                out.append(("projection", f"{int((~rows).sum())} of {n} points' {key} is "
                                          f"not the projection of their position"))
    return out


def _fingerprint(value) -> bytes:
    from stylekit.model.regions import Regions
    if isinstance(value, Regions):
        # its content, byte for byte (pickle's framing of the whole object depends on how
        # numpy shares dtype objects, which a round trip changes); timings left out: they
        # differ from run to run by design
        import shapely
        value = (shapely.to_wkb(value.polygons).tolist(), value.region_class.tolist(),
                 value.material.tolist(), value.depth.tobytes(), value.ndotl.tobytes(),
                 np.asarray(value.face).tobytes(), np.asarray(value.point).tobytes(),
                 [np.asarray(c).tobytes() for c in value.curves], tuple(value.bands),
                 sorted((k, v) for k, v in value.stats.items() if not k.startswith("seconds")))
    return pickle.dumps(value, protocol=4)


def check_regions(out) -> list:
    """(check, message) pairs for a regions algorithm's output: None or a
    :class:`~stylekit.model.regions.Regions` of valid, non-overlapping polygons, one class,
    material, depth, face, sample point and curve list each."""
    import shapely

    from stylekit.model.regions import Regions
    if out is None:
        return []
    if not isinstance(out, Regions):
        return [("type", f"expected stylekit.model.regions.Regions or None, got "
                         f"{type(out).__name__}")]
    n = len(out.polygons)
    found = []
    for name in ("region_class", "material", "depth", "ndotl", "face", "point", "curves"):
        if len(getattr(out, name)) != n:
            found.append(("shape", f"Regions.{name} has {len(getattr(out, name))} entries "
                                   f"for {n} polygons"))
    if n:
        if not np.all(shapely.is_valid(out.polygons)):
            found.append(("geometry", "a region polygon is not valid (shapely)"))
        else:
            total = float(shapely.area(out.polygons).sum())
            union = shapely.union_all(out.polygons).area
            if total - union > 1e-6 * max(total, 1.0):
                found.append(("geometry", f"regions overlap by {total - union:.3g} px^2"))
    return found


def _output_problems(algo, out, data, scene, registry=None) -> list:
    """(check, message) pairs for one direct output of ``algo`` (with the kinds and
    plugin attributes of ``registry``, see :func:`check_curves`)."""
    from stylekit.model.curves import Curves
    from stylekit.dispatch import check_adds
    from stylekit.model.drawing import Drawing
    from stylekit.errors import PluginError
    stage = algo.stage
    if stage in CURVE_STAGES:
        found = check_curves(out, scene, projected=stage != "contours",
                             kinds=getattr(registry, "kinds", None),
                             attributes=getattr(registry, "attributes", None))
        if stage == "contours" and isinstance(out, Curves) and out.n_curves and \
                not {"kind", "nature"} <= set(out.curve_attrs):
            found.append(("shape", "contour curves need per-curve 'kind' and 'nature' "
                                   "(kind_curve_attrs)"))
    elif stage == "stylize":
        found = [] if isinstance(out, Drawing) else \
            [("type", f"expected a stylekit.model.drawing.Drawing, got {type(out).__name__}")]
        for layer in getattr(out, "layers", []) if not found else []:
            for item in getattr(layer, "items", []):
                pts = np.asarray(getattr(item, "points", np.zeros((0, 2))))
                if pts.ndim != 2 or pts.shape[1:] != (2,) or not np.all(np.isfinite(pts)):
                    found.append(("shape", f"layer '{layer.name}': a primitive's points are "
                                           f"not finite (n, 2) px"))
                    break
                if not isinstance(getattr(item, "kind", None), str):
                    found.append(("type", f"layer '{layer.name}': a primitive's kind is not "
                                          f"a str (it becomes data-kind)"))
                    break
    elif stage == "emit":
        found = [] if isinstance(out, str) else \
            [("type", f"expected the document as str, got {type(out).__name__}")]
    elif stage == "regions":
        found = check_regions(out)
    else:
        found = []
    if stage in CURVE_STAGES and isinstance(out, Curves):
        try:
            check_adds(algo, data if stage != "contours" else None, out, structure=False)
        except PluginError as exc:
            found.append(("contract", str(exc)))
    return found


def _crash(exc: BaseException) -> str:
    """One exception as its type, message and the innermost frame (file:line)."""
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}{where}"


def _call(algo, ctx, data, params, stages):
    """``algo``'s output for ``data``, called exactly as the dispatcher calls it (with the
    registry's curve kinds active)."""
    from stylekit.dispatch import check_reads, use_registry
    if algo.stage != "contours":
        check_reads(algo, data)
    with use_registry(ctx, algo.stage):
        if algo.prepare is not None:
            algo.prepare(ctx, **params)
        if algo.stage == "stylize":
            return algo.fn(ctx, data, regions=stages.get("regions"), **params)
        return algo.fn(ctx, data, **params)


def _stage_input(stage, stages):
    from stylekit.stages import STAGES
    if stage == "contours":
        return None
    return stages[STAGES[STAGES.index(stage) - 1]] if stage != "stylize" else \
        stages["trimming"]


def _run_direct(algo, manager, name, size, params) -> list:
    """The algorithm called on its own with the suite pipeline's input for its stage."""
    from stylekit.errors import PluginError, StylekitError
    from stylekit.pipeline import FrameContext
    from stylekit.stages import STAGES
    scene, stages = _baseline(manager, name, size)
    style = _style_for(manager, scene, algo, params)
    resolved = dict(style.choices(algo.stage)[0].params)
    before = {s: stages[s] for s in STAGES[:STAGES.index(algo.stage)]}
    data = _stage_input(algo.stage, stages)
    pristine = _fingerprint(data)
    outs, modified = [], False
    for _ in range(2):
        ctx = FrameContext(scene, style, manager.registry, stages=dict(before),
                           hook=manager.pm.hook)
        given = copy.deepcopy(data)  # the cached input stays intact for the next algorithm
        try:
            outs.append(_call(algo, ctx, given, resolved, before))
        except PluginError as exc:
            return [("contract", str(exc))]
        except StylekitError:
            return []  # a message for the user (a light is needed, ...): not a crash
        except Exception as exc:
            return [("crash", _crash(exc))]
        modified = modified or _fingerprint(given) != pristine
    found = _output_problems(algo, outs[0], data, scene, manager.registry)
    try:
        first = _fingerprint(outs[0])
        again = _fingerprint(pickle.loads(first))
    except Exception as exc:
        return found + [("pickle", f"the output does not pickle: {_crash(exc)}")]
    if again != first:
        found.append(("pickle", "the output changes when pickled and unpickled"))
    if _fingerprint(outs[1]) != first:
        found.append(("determinism", "two calls with the same input gave different outputs"))
    if modified:
        found.append(("input", "the algorithm modified its input in place (later stages "
                               "and ctx.stages share it): work on copies"))
    return found


def _run_pipeline(algo, manager, name, size, params) -> list:
    """Full renders with the algorithm in its stage: later stages accept its output, the
    invariant holds after it, two fresh scenes give the same bytes."""
    from stylekit.model.curves import Curves
    from stylekit.errors import PluginError, PluginFailed, StylekitError
    from stylekit.pipeline import render_frame
    texts, found = [], []
    for i in range(2):
        scene = make_scene(name, size)
        try:
            result = render_frame(scene, _style_for(manager, scene, algo, params), manager)
        except PluginFailed as exc:  # the dispatcher's name for a plugin's exception
            return [("crash", str(exc))]
        except PluginError as exc:
            return [("contract", str(exc))]
        except StylekitError:
            return []
        except Exception as exc:
            return [("crash", f"with it in the pipeline: {_crash(exc)}")]
        texts.append(result.text)
        out = result.stages.get(algo.stage)
        if i == 0 and algo.stage in CURVE_STAGES and isinstance(out, Curves):
            found += [(check, f"in a full render: {msg}")
                      for check, msg in check_curves(
                          out, scene, projected=True, kinds=manager.registry.kinds,
                          attributes=manager.registry.attributes)
                      if check in ("back-references", "projection")]
    if isinstance(texts[0], str) and texts[0] != texts[1]:
        found.append(("determinism", "two renders of the same scene gave different "
                                     "documents"))
    return found


def _label(algo) -> str:
    return f"{algo.stage}/{algo.name}"


def _resolve(algo, manager):
    """(manager, the registered algorithm) for ``algo``, or a Problem."""
    from stylekit.errors import PluginError
    if manager is not None:
        have = manager.registry.stage(algo.stage).get(algo.name)
        if have is not None and (have is algo or have == algo):
            return manager, have
        if have is not None:
            return None, Problem(_label(algo), "", "load",
                                 f"the manager holds another {algo.stage} algorithm "
                                 f"'{algo.name}' ({have.source})")
    try:
        mgr = manager_for(algo)
    except PluginError as exc:
        return None, Problem(_label(algo), "", "load", str(exc))
    return mgr, mgr.registry.get(algo.stage, algo.name)


def check_algorithm(algo, manager=None, *, scenes=SCENES, params=None, spawn: bool = False,
                    size: tuple = SIZE) -> list:
    """Run the contract suite over one algorithm; the problems found (empty: it passes).

    :param algo: a :class:`~stylekit.registry.Algorithm`.
    :param manager: a Manager whose registry holds ``algo`` (the built-ins are taken from
        it too); default: :func:`manager_for` the algorithm.
    :param scenes: names from :data:`SCENES`.
    :param params: parameter values to use instead of the defaults (checked as a style's).
    :param spawn: also render a :class:`stylekit.RenderJob` with it in a spawned worker
        process (about a second more: the worker imports stylekit).
    :param size: (width, height) px of the scenes.
    :returns: a list of :class:`Problem`.
    """
    manager, algo_or_problem = _resolve(algo, manager)
    if manager is None:
        return [algo_or_problem]
    algo = algo_or_problem
    from stylekit.errors import StyleError
    try:
        algo.resolve(dict(params or {}), f"{algo.stage} '{algo.name}'")
    except StyleError as exc:
        return [Problem(_label(algo), "", "params", str(exc))]
    problems = []
    for name in scenes:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            found = _run_direct(algo, manager, name, size, params)
            seen = {check for check, _ in found}
            if not seen & {"crash", "type", "contract"}:  # else a render fails the same way
                found += [(c, m) for c, m in _run_pipeline(algo, manager, name, size, params)
                          if c not in seen]
        seen = set()
        for w in caught:
            if issubclass(w.category, RuntimeWarning):
                text = f"{w.message} ({w.filename}:{w.lineno})"
                if text not in seen:
                    seen.add(text)
                    found.append(("warning", f"numpy RuntimeWarning: {text}"))
        problems += [Problem(_label(algo), name, check, msg) for check, msg in found]
    if spawn:
        problems += check_render_job(algo, manager, size=size, params=params)
    return problems


def check_plugin(plugin, manager=None, **kwargs) -> list:
    """:func:`check_algorithm` over every algorithm ``plugin`` registers (a module or
    object with hook implementations); a plugin that fails to load, or registers
    nothing, is one Problem.  ``kwargs`` go to :func:`check_algorithm`."""
    from stylekit.errors import PluginError
    label = getattr(plugin, "__name__", type(plugin).__name__)
    try:
        manager = manager if manager is not None else manager_for(plugin)
        algos = plugin_algorithms(plugin, manager)
    except PluginError as exc:
        return [Problem(label, "", "load", str(exc))]
    if not algos:
        return [Problem(label, "", "load", "registers no algorithm "
                                           "(stylekit_register_algorithms returned none)")]
    return [p for a in algos for p in check_algorithm(a, manager, **kwargs)]


def _worker_env() -> None:
    # the plugin comes by --plugin in the worker: an entry point must not load it twice
    import os
    os.environ["STYLEKIT_DISABLE_PLUGIN_AUTOLOAD"] = "1"


def check_render_job(algo, manager, scene: str = "sphere", size: tuple = SIZE,
                     params=None) -> list:
    """A :class:`stylekit.RenderJob` with ``algo`` in its stage, rendered in a spawned
    worker process (the plugin imported there by module name), gives the SVG an
    in-process render gives.  A plugin whose module cannot be imported by name in a fresh
    process (a ``.py`` file, ``__main__``) gets a Problem saying so."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from stylekit.jobs import RenderJob, render_job
    from stylekit.pipeline import render_frame
    module = getattr(algo.fn, "__module__", "") or ""
    builtin = algo.source.startswith("built-in")
    if not builtin and (module == "__main__" or module.startswith("stylekit_local_")
                        or importlib.util.find_spec(module) is None):
        return [Problem(_label(algo), scene, "render-job",
                        f"its module '{module}' cannot be imported by name in a worker "
                        f"process: install the plugin (or put it on PYTHONPATH)")]
    sc = make_scene(scene, size)
    style = _style_for(manager, sc, algo, params)
    here = render_frame(sc, style, manager).text
    job = RenderJob(tuple(sc.meshes), style=style, camera=sc.camera, lights=tuple(sc.lights),
                    plugins=() if builtin else (module,))
    try:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_worker_env) as pool:
            there = pool.submit(render_job, job).result(timeout=120).svg
    except Exception as exc:
        return [Problem(_label(algo), scene, "render-job", _crash(exc))]
    if there != here:
        return [Problem(_label(algo), scene, "render-job",
                        "the worker's SVG differs from the in-process one")]
    return []


# -- helpers for an author's own tests ------------------------------------------------------

def run_algorithm(algo, scene, params=None, manager=None):
    """``algo``'s output on ``scene`` (a Scene or a :data:`SCENES` name), with the input the
    suite pipeline gives its stage there: for a contour generator, its own curves (before
    the dispatcher adds ``screen``, ``depth`` and ``node``).

    :param params: parameter values (defaults for the rest).
    """
    from stylekit.pipeline import FrameContext, render_frame
    from stylekit.stages import STAGES
    manager, algo = _resolve(algo, manager)
    if manager is None:
        raise RuntimeError(str(algo))
    sc = make_scene(scene) if isinstance(scene, str) else scene
    style = _style_for(manager, sc, algo, params)
    before = {}
    if algo.stage != "contours":
        stages = render_frame(sc, _style_for(manager, sc), manager).stages
        before = {s: stages[s] for s in STAGES[:STAGES.index(algo.stage)]}
    ctx = FrameContext(sc, style, manager.registry, stages=dict(before), hook=manager.pm.hook)
    return _call(algo, ctx, _stage_input(algo.stage, before) if before else None,
                 dict(style.choices(algo.stage)[0].params), before)


def render(scene, style=None, plugins=(), manager=None, overrides=None) -> str:
    """The SVG of ``scene`` (a Scene or a :data:`SCENES` name) with ``style`` (None for the
    default, a built-in name, a ``.style`` path or a Style) and the built-ins plus
    ``plugins`` (see :func:`manager_for`)."""
    from stylekit.api import resolve_style
    from stylekit.pipeline import render_frame
    manager = manager if manager is not None else manager_for(*plugins)
    sc = make_scene(scene) if isinstance(scene, str) else scene
    return render_frame(sc, resolve_style(style, manager.registry, overrides), manager).text


def contract_tests(*plugins, manager=None, scenes=SCENES, params=None, spawn: bool = False):
    """A pytest test function running :func:`check_algorithm` for every algorithm of
    ``plugins`` (modules, plugin objects or Algorithm records) on every scene, one test
    case each (ids ``stage-name-scene``); assign it to a ``test_`` name in a test module.

    ``spawn=True`` adds one ``render-job`` case per algorithm (see
    :func:`check_render_job`).  A plugin that fails to load gives one failing case.
    """
    import pytest

    from stylekit.errors import PluginError
    from stylekit.registry import Algorithm
    cases, broken = [], []
    try:
        mgr = manager if manager is not None else manager_for(*plugins)
        for p in plugins:
            algos = [mgr.registry.get(p.stage, p.name)] if isinstance(p, Algorithm) else \
                plugin_algorithms(p, mgr)
            if not algos:
                broken.append(f"{getattr(p, '__name__', p)!s}: registers no algorithm")
            for a in algos:
                cases += [(a, s) for s in scenes] + ([(a, "render-job")] if spawn else [])
    except PluginError as exc:
        broken.append(str(exc))
        mgr = None
    if broken:
        def test_contract_load():
            pytest.fail("\n".join(broken), pytrace=False)
        return test_contract_load

    @pytest.mark.parametrize("algorithm,scene", cases,
                             ids=[f"{a.stage}-{a.name}-{s}" for a, s in cases])
    def test_contract(algorithm, scene):
        if scene == "render-job":
            problems = check_render_job(algorithm, mgr, params=params)
        else:
            problems = check_algorithm(algorithm, mgr, scenes=(scene,), params=params)
        if problems:
            pytest.fail("\n".join(map(str, problems)), pytrace=False)
    return test_contract


# -- pytest fixtures (``pytest_plugins = ["stylekit.testing"]``) ----------------------------

try:
    import pytest as _pytest
except ImportError:  # pytest is for tests only; the checks above do not need it
    _pytest = None

if _pytest is not None:
    @_pytest.fixture(params=SCENES)
    def stylekit_scene(request):
        """Every contract scene in turn (a fresh Scene per test)."""
        return make_scene(request.param)

    @_pytest.fixture(scope="session")
    def stylekit_manager():
        """The built-in algorithms only (no entry points), loaded once per session."""
        return manager_for()

    def _scene_fixture(name):
        def fixture():
            return make_scene(name)
        fixture.__name__ = f"{name}_scene"
        fixture.__doc__ = f"A fresh '{name}' contract scene (see make_scene)."
        return _pytest.fixture(name=f"{name}_scene")(fixture)

    sphere_scene = _scene_fixture("sphere")
    box_scene = _scene_fixture("box")
    torus_scene = _scene_fixture("torus")
    tube_scene = _scene_fixture("tube")
    lit_scene = _scene_fixture("lit")
    triangle_scene = _scene_fixture("triangle")
    offscreen_scene = _scene_fixture("offscreen")
    inside_box_scene = _scene_fixture("inside_box")
