"""Struct-of-arrays polylines with per-point and per-curve attributes.

A :class:`Curves` holds C polylines with N points in total.  Curve ``i`` is the point
range ``offsets[i]:offsets[i+1]`` (CSR layout).  ``points`` are world positions; every
other per-point quantity lives in ``attrs`` (first dimension N), every per-curve one in
``curve_attrs`` (first dimension C).  Stages read attributes and add attributes; the
docs' attribute table lists each one with its unit.  Curve kinds live in
:mod:`stylekit.model.kinds` (re-exported here).

Every attribute is declared once in :mod:`stylekit.model.attributes` (shape, dtype, unit, how it
interpolates along a curve and combines where curves join); every operation here follows
those declarations.  The docs' attribute table is generated from them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stylekit.geometry.topology import ranges
from stylekit.model.attributes import interpolate, lookup
from stylekit.model.kinds import (  # noqa: F401
    BUILTIN_KINDS, BUILTIN_TABLE, KIND_CODE, KIND_NAME, KINDS, MAX_KINDS, RESERVED_KINDS, Kind,
    KindTable, active_kinds, kind_bit, kind_curve_attrs, use_kinds)


def needs_depth_step(curves: "Curves") -> np.ndarray:
    """(C,) bool: curves that visibility must also confirm as a depth step -- face-normal
    silhouettes that are nothing else (not also a crease or border).  A smooth silhouette
    (``smooth`` curve attribute) lies on the front surface inside the faces, not at the
    depth step, so it is exempt."""
    nature = curves.curve_attrs.get("nature", np.zeros(curves.n_curves, np.int32))
    smooth = curves.curve_attrs.get("smooth", np.zeros(curves.n_curves, bool))
    return (nature == kind_bit("silhouette")) & ~smooth


@dataclass
class Curves:
    """C polylines, N points, CSR offsets (see the module docstring for attributes).

    :param points: (N, 3) float64 world positions.
    :param offsets: (C + 1,) int64, ``offsets[0] == 0`` and ``offsets[-1] == N``.
    :param attrs: per-point arrays, first dimension N.
    :param curve_attrs: per-curve arrays, first dimension C.
    """

    points: np.ndarray
    offsets: np.ndarray
    attrs: dict = field(default_factory=dict)
    curve_attrs: dict = field(default_factory=dict)

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=np.float64).reshape(-1, 3)
        self.offsets = np.asarray(self.offsets, dtype=np.int64)

    # -- sizes -----------------------------------------------------------------------------
    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_curves(self) -> int:
        return len(self.offsets) - 1

    def __len__(self) -> int:
        return self.n_curves

    def sizes(self) -> np.ndarray:
        """(C,) number of points of each curve."""
        return np.diff(self.offsets)

    def curve_of_point(self) -> np.ndarray:
        """(N,) index of the curve each point belongs to."""
        return np.repeat(np.arange(self.n_curves), self.sizes())

    def kinds(self, table: "KindTable | None" = None) -> list:
        """Kind name of each curve.

        :param table: the kinds the curves were made with (a registry's ``kinds``);
            default: those of the running render (:data:`KINDS`).
        :raises ValueError: a kind the table does not have (a plugin's, read outside
            its render without ``table``), with what to pass instead."""
        names = (table if table is not None else active_kinds()).names
        kind = self.curve_attrs.get("kind", np.zeros(0, np.int8))
        bad = (kind < 0) | (kind >= len(names))
        if bad.any():  # a plugin's kind, read outside its render
            which = "given" if table is not None else "of the running render"
            raise ValueError(f"curve kind index {int(kind[bad][0])} is not one of the "
                             f"{len(names)} kinds {which}: pass the registry's, "
                             f"curves.kinds(manager.registry.kinds)")
        return [names[k] for k in kind]

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def empty(cls) -> "Curves":
        """No curves."""
        return cls(np.zeros((0, 3)), np.zeros(1, np.int64))

    @classmethod
    def from_segments(cls, a: np.ndarray, b: np.ndarray, attrs_a: dict, attrs_b: dict,
                      curve_attrs: dict) -> "Curves":
        """Two-point curves a[i] -> b[i], with per-end attributes and per-curve attributes."""
        n = len(a)
        pts = np.empty((2 * n, 3))
        pts[0::2], pts[1::2] = a, b
        attrs = {}
        for k in attrs_a:
            va, vb = np.asarray(attrs_a[k]), np.asarray(attrs_b[k])
            out = np.empty((2 * n,) + va.shape[1:], dtype=np.result_type(va, vb))
            out[0::2], out[1::2] = va, vb
            attrs[k] = out
        return cls(pts, np.arange(0, 2 * n + 1, 2, dtype=np.int64), attrs, dict(curve_attrs))

    @staticmethod
    def concat(parts: list) -> "Curves":
        """Concatenate curve sets; attributes missing from a part are filled (-1 / 0 / nan)."""
        parts = [p for p in parts if p.n_curves]
        if not parts:
            return Curves.empty()
        if len(parts) == 1:
            return parts[0]

        def merged(getter, sizer):
            names = []
            for p in parts:
                names += [k for k in getter(p) if k not in names]
            out = {}
            for k in names:
                ref = next(getter(p)[k] for p in parts if k in getter(p))
                chunks = []
                for p in parts:
                    if k in getter(p):
                        chunks.append(getter(p)[k])
                    else:
                        chunks.append(np.full((sizer(p),) + ref.shape[1:],
                                              lookup(k, ref).fill, dtype=ref.dtype))
                out[k] = np.concatenate(chunks)
            return out

        offs = [np.zeros(1, np.int64)]
        base = 0
        for p in parts:
            offs.append(p.offsets[1:] + base)
            base += p.n_points
        return Curves(np.concatenate([p.points for p in parts]), np.concatenate(offs),
                      merged(lambda p: p.attrs, lambda p: p.n_points),
                      merged(lambda p: p.curve_attrs, lambda p: p.n_curves))

    def select_curves(self, keep: np.ndarray) -> "Curves":
        """The curves where ``keep`` (C,) is True (or the given curve indices), in order."""
        idx = np.flatnonzero(keep) if np.asarray(keep).dtype == bool else np.asarray(keep)
        sizes = self.sizes()[idx]
        starts = self.offsets[idx]
        point_idx = ranges(starts, sizes)
        return Curves(self.points[point_idx], np.r_[0, np.cumsum(sizes)].astype(np.int64),
                      {k: v[point_idx] for k, v in self.attrs.items()},
                      {k: v[idx] for k, v in self.curve_attrs.items()})

    def gather(self, point_idx: np.ndarray, sizes: np.ndarray, curve_idx: np.ndarray) -> "Curves":
        """New curves made of ``points[point_idx]`` split into runs of ``sizes``; curve
        attributes are taken from ``curve_idx`` (C',)."""
        return Curves(self.points[point_idx], np.r_[0, np.cumsum(sizes)].astype(np.int64),
                      {k: v[point_idx] for k, v in self.attrs.items()},
                      {k: v[curve_idx] for k, v in self.curve_attrs.items()})

    def resample(self, step: float, scene) -> "Curves":
        """Insert points so no segment is longer than ``step`` px on screen.

        New points are interpolated in world space (a straight 3D segment projects to a
        straight 2D one) and get every attribute by its declared rule
        (:func:`stylekit.model.attributes.interpolate`): ``screen`` and ``depth`` projected,
        back-references located on the mesh, ``inserted`` True.

        :param step: px (> 0).
        :param scene: the Scene (camera and mesh).
        """
        s = self.attrs["screen"]
        cid = self.curve_of_point()
        seg_len = np.linalg.norm(np.diff(s, axis=0), axis=1)
        inside = cid[1:] == cid[:-1]
        extra = np.where(inside & np.isfinite(seg_len),
                         np.maximum(np.ceil(seg_len / step) - 1, 0), 0).astype(np.int64)
        extra = np.minimum(extra, 4096)
        if not extra.any():
            return self
        reps = np.r_[extra + 1, 1]  # point i is followed by extra[i] new points
        src = np.repeat(np.arange(self.n_points), reps)
        first = np.r_[0, np.cumsum(reps)[:-1]]
        k = np.arange(len(src)) - np.repeat(first, reps)
        frac = k / np.repeat(np.r_[extra, 0] + 1, reps)
        nxt = np.minimum(src + 1, self.n_points - 1)
        attrs = dict(self.attrs)
        attrs.setdefault("inserted", np.zeros(self.n_points, bool))
        pts, attrs = interpolate(Curves(self.points, self.offsets, attrs), src, nxt, frac,
                                 scene)
        sizes = np.bincount(np.repeat(cid, reps), minlength=self.n_curves)
        return Curves(pts, np.r_[0, np.cumsum(sizes)].astype(np.int64), attrs,
                      dict(self.curve_attrs))

    def screen_lengths(self) -> np.ndarray:
        """(C,) projected length of each curve, px (needs the ``screen`` attribute)."""
        s = self.attrs["screen"]
        seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
        cid = self.curve_of_point()
        inside = cid[1:] == cid[:-1]
        return np.bincount(cid[1:][inside], weights=seg[inside], minlength=self.n_curves)


def fill_along_curves(curves, values: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """``values`` (N, ...) with the points without one (``~ok``, (N,) bool) given it
    interpolated by point index from the valid points of their curve (0 on a curve with
    none)."""
    out = np.where(ok.reshape((-1,) + (1,) * (values.ndim - 1)), values, 0.0)
    if ok.all():
        return out
    offs = curves.offsets
    cid = curves.curve_of_point()
    for c in np.unique(cid[~ok]):  # only curves that miss values: few
        lo, hi = offs[c], offs[c + 1]
        idx = np.arange(lo, hi)
        good = ok[lo:hi]
        if not good.any():
            continue
        bad = idx[~good]
        for k in range(values.shape[1] if values.ndim > 1 else 1):
            col = out[lo:hi, k] if values.ndim > 1 else out[lo:hi]
            filled = np.interp(bad, idx[good], col[good])
            if values.ndim > 1:
                out[bad, k] = filled
            else:
                out[bad] = filled
    return out
