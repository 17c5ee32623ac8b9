"""The expression interpreter: checked AST -> numpy arrays, one evaluation per layer.

Numbers are float arrays over all points of the layer's curves (or scalars for
constants), colours (..., 4) RGBA in 0..1, booleans bool arrays.  Nothing here calls
``eval``: every node type has its own numpy rule.
"""
from __future__ import annotations

import numpy as np

from stylekit.model.curves import KIND_CODE
from stylekit.errors import StyleError
from stylekit.dsl import ast as A
from stylekit.dsl.names import COLOR_NAMES
from stylekit.dsl.parser import parse_color


class Env:
    """What expressions can read.

    :param attrs: name -> (N,) array or a zero-argument callable computing it lazily.
    :param params: name -> constant value.
    :param curve_id: (N,) int64 stable identity of each point's curve (for noise).
    :param seed: the style's seed.
    :param nature: (N,) int32 kind bitmask per point.
    """

    def __init__(self, attrs=None, params=None, curve_id=None, seed=0, nature=None):
        self.attrs = attrs or {}
        self.params = params or {}
        self.curve_id = curve_id
        self.seed = seed
        self.nature = nature
        self._cache = {}

    def with_attr(self, name, value) -> "Env":
        """A copy in which attribute ``name`` reads ``value``; the others, and what this
        environment computed of them already, are shared."""
        out = Env(dict(self.attrs), self.params, self.curve_id, self.seed, self.nature)
        out._cache = {k: v for k, v in self._cache.items() if k != name}
        out.attrs[name] = value
        return out

    def attr(self, name):
        if name not in self._cache:
            v = self.attrs[name]
            self._cache[name] = v() if callable(v) else v
        return self._cache[name]


def evaluate(n, env: Env):
    """Value of the checked expression ``n`` in ``env``; angles (deg) become radians."""
    if isinstance(n, A.Num):
        return np.radians(n.value) if n.unit == "deg" else n.value
    if isinstance(n, A.Color):
        return np.asarray(n.rgba, float)
    if isinstance(n, A.Bool):
        return n.value
    if isinstance(n, A.Str):
        return n.value
    if isinstance(n, A.Name):
        if n.id in env.params:
            return env.params[n.id]
        if n.id in env.attrs:
            return env.attr(n.id)
        if n.id in COLOR_NAMES:
            return np.asarray(parse_color(COLOR_NAMES[n.id]), float)
        raise StyleError(f"unknown name '{n.id}'", n.loc)
    if isinstance(n, A.Unary):
        v = evaluate(n.operand, env)
        return np.logical_not(v) if n.op == "not" else -np.asarray(v, float)
    if isinstance(n, A.Cond):
        t = np.asarray(evaluate(n.test, env))
        a, b = evaluate(n.then, env), evaluate(n.other, env)
        if np.ndim(a) and np.shape(a)[-1:] == (4,) or np.ndim(b) and np.shape(b)[-1:] == (4,):
            return np.where(np.asarray(t)[..., None], a, b)  # colours
        return np.where(t, a, b)
    if isinstance(n, A.Binary):
        return _binary(n, env)
    if isinstance(n, A.Call):
        return _call(n, [evaluate(a, env) for a in n.args], env)
    raise StyleError("unsupported expression", n.loc)


def _binary(n, env):
    if n.op == "in":
        bits = 0
        for t in n.right.items:
            bits |= 1 << KIND_CODE[t]
        return (env.nature & bits) != 0
    a, b = evaluate(n.left, env), evaluate(n.right, env)
    op = n.op
    if isinstance(a, str) or isinstance(b, str):  # names: object == "/World/Arm"
        same = np.asarray(a, dtype=object) == np.asarray(b, dtype=object)
        return same if op == "==" else ~same
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if op == "+":
            return np.add(a, b)
        if op == "-":
            return np.subtract(a, b)
        if op == "*":
            return np.multiply(a, b)
        if op == "/":
            return np.true_divide(a, b)
        if op == "^":
            return np.power(np.asarray(a, float), b)
    return {"<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal,
            "==": np.equal, "!=": np.not_equal, "and": np.logical_and,
            "or": np.logical_or}[op](a, b)


def _call(n, args, env):
    f = n.fn
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if f == "taper":
            u, a = np.asarray(args[0], float), np.asarray(args[1], float)
            b = np.asarray(args[2], float) if len(args) > 2 else a
            up = np.where(a > 0, u / np.where(a > 0, a, 1), 1.0)
            down = np.where(b > 0, (1 - u) / np.where(b > 0, b, 1), 1.0)
            return np.clip(np.minimum(up, down), 0.0, 1.0)
        if f == "sin":
            return np.sin(args[0])
        if f == "cos":
            return np.cos(args[0])
        if f == "abs":
            return np.abs(args[0])
        if f == "min":
            return _reduce(np.minimum, args)
        if f == "max":
            return _reduce(np.maximum, args)
        if f == "clamp":
            return np.minimum(np.maximum(args[0], args[1]), args[2])
        if f == "mix":
            a, b, t = args
            t = np.asarray(t, float)
            if np.ndim(a) and np.shape(a)[-1:] == (4,):
                t = t[..., None] if t.ndim else t
            return np.asarray(a, float) + (np.asarray(b, float) - np.asarray(a, float)) * t
        if f == "smoothstep":
            e0, e1, x = (np.asarray(v, float) for v in args)
            t = np.clip((x - e0) / np.where(e1 != e0, e1 - e0, 1.0), 0.0, 1.0)
            return t * t * (3 - 2 * t)
        if f == "pow":
            return np.power(np.asarray(args[0], float), args[1])
        if f == "sqrt":
            return np.sqrt(np.maximum(np.asarray(args[0], float), 0.0))
        if f == "rgb":
            r, g, b = (np.asarray(v, float) / 255.0 for v in args[:3])
            a = np.asarray(args[3], float) if len(args) > 3 else np.ones_like(r)
            return np.clip(np.stack(np.broadcast_arrays(r, g, b, a), axis=-1), 0.0, 1.0)
        if f == "hsl":
            h = np.asarray(args[0], float)
            h = h if n.args[0].__class__ is not A.Num or n.args[0].unit == "deg" \
                else np.radians(h)  # a plain hue literal is in degrees
            h = (np.degrees(h) % 360.0) / 360.0
            s_, l_ = np.asarray(args[1], float), np.asarray(args[2], float)
            a = np.asarray(args[3], float) if len(args) > 3 else np.ones_like(l_)
            q = np.where(l_ < 0.5, l_ * (1 + s_), l_ + s_ - l_ * s_)
            p = 2 * l_ - q

            def chan(t):
                t = t % 1.0
                return np.where(t < 1 / 6, p + (q - p) * 6 * t, np.where(
                    t < 0.5, q, np.where(t < 2 / 3, p + (q - p) * (2 / 3 - t) * 6, p)))
            rgb = [chan(h + 1 / 3), chan(h), chan(h - 1 / 3)]
            return np.clip(np.stack(np.broadcast_arrays(*rgb, a), axis=-1), 0.0, 1.0)
        if f == "noise":
            extra = int(np.asarray(args[1]).ravel()[0]) if len(args) > 1 else 0
            return value_noise(np.asarray(args[0], float), env.curve_id, env.seed + extra)
    raise StyleError(f"unknown function '{f}'", n.loc)


def _reduce(fn, args):
    out = args[0]
    for a in args[1:]:
        out = fn(out, a)
    return out


def _hash(*keys) -> np.ndarray:
    """SplitMix64 over int64 arrays: deterministic, platform-independent."""
    h = np.uint64(0x9E3779B97F4A7C15)
    out = np.zeros(np.broadcast(*keys).shape, np.uint64) + h
    with np.errstate(over="ignore"):
        for k in keys:
            out = out ^ np.asarray(k).astype(np.uint64)
            out = (out ^ (out >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
            out = (out ^ (out >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
            out = out ^ (out >> np.uint64(31))
    return out


def value_noise(x: np.ndarray, curve_id, seed: int) -> np.ndarray:
    """Smooth 1D value noise in [-1, 1] at ``x``, one independent stream per curve id."""
    cid = np.zeros(np.shape(x), np.int64) if curve_id is None else np.asarray(curve_id)
    i = np.floor(x)
    t = x - i
    t = t * t * (3 - 2 * t)
    i = i.astype(np.int64)

    def lattice(k):
        return _hash(np.int64(seed), cid, k).astype(np.float64) / 2.0 ** 64 * 2.0 - 1.0
    return lattice(i) * (1 - t) + lattice(i + 1) * t
