"""The stages of a frame, in pipeline order: the one place that spells the order.

The registry indexes algorithms by these names, the pipeline runs them in this order,
the style checker and the contract suite read them from here.
"""
from __future__ import annotations

#: Stages in pipeline order (``stylize`` and ``emit`` together are DESIGN.md's stage 8).
STAGES = ("contours", "visibility", "cleanup", "chaining", "orientation", "trimming",
          "regions", "stylize", "emit")
#: Stages where a style may select several algorithms that all run (their outputs join).
MULTI_STAGES = frozenset({"contours", "trimming"})
#: Stages whose input and output are Curves (the curve stages, before regions).
CURVE_STAGES = STAGES[:STAGES.index("regions")]


def previous_stage(stage: str) -> str | None:
    """The stage before ``stage`` in pipeline order (None for the first)."""
    i = STAGES.index(stage)
    return STAGES[i - 1] if i else None
