"""The style language: ``.style`` text -> AST (lark) -> checked :class:`stylekit.model.style.Style`.

:func:`stylekit.dsl.load.load_style` is the entry point; nothing here ever runs Python
from a style: expressions are interpreted by :mod:`stylekit.dsl.evaluate`.
"""
