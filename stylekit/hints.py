""""Did you mean" suggestions for misspelt names, one wording for every message.

Every unknown-name error (stages, algorithms, parameters, kinds, style names, keywords)
suggests the closest valid name through :func:`did_you_mean`, so the phrase and the
closeness threshold are the same everywhere.
"""
from __future__ import annotations

import difflib
from collections.abc import Mapping

#: how alike a suggestion must be (difflib's ratio, 0..1): difflib's own default, which
#: keeps two-letter slips and drops unrelated words
CUTOFF = 0.6


def did_you_mean(name: str, options, sep: str = "; ", spelled: Mapping | None = None) -> str:
    """``"; did you mean 'x'?"`` for the option closest to ``name``, or ``""`` when none
    is close enough (:data:`CUTOFF`).

    :param options: the valid names (any iterable of str; a dict gives its keys).
    :param sep: what goes before the phrase: ``"; "`` to append it to a message, ``""``
        for a hint standing on its own line.
    :param spelled: what to suggest for each option, when that is not the option itself
        (a property suggested as ``stroke color`` where a statement starts).
    """
    close = difflib.get_close_matches(name, list(options), n=1, cutoff=CUTOFF)
    if not close:
        return ""
    shown = spelled[close[0]] if spelled is not None else close[0]
    return f"{sep}did you mean '{shown}'?"
