"""The golden corpus: a refactor leaves every output byte-identical.

A change that alters pictures on purpose regenerates the corpus with
``python tests/golden/corpus.py --write`` and says so in its commit message.

One test per group of cases (a model's every style, or the command-line cases), so that
parallel workers share the corpus; together the groups cover every hash in hashes.json.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import corpus  # noqa: E402

WANT = json.loads(corpus.HASHES.read_text())
#: the first part of every case's name: each model's styles, the demo's, the CLI cases
GROUPS = ("cow", "elephant", "fandisk", "demo", "cli")


def test_the_groups_cover_the_whole_corpus():
    assert len(WANT) >= 80  # 19 styles x 4 scenes and the command-line cases
    assert {k.split("/", 1)[0] for k in WANT} == set(GROUPS)
    names = [name for name, _ in corpus.api_cases()]
    names += [name for name, _, _ in corpus.cli_cases(Path("."))]
    assert {n.split("/", 1)[0] for n in names} == set(GROUPS)


@pytest.mark.slow
@pytest.mark.parametrize("group", GROUPS)
def test_every_golden_output_is_byte_identical(tmp_path, group):
    want = {k: v for k, v in WANT.items() if k.startswith(f"{group}/")}
    got = corpus.compute(tmp_path, only=(f"{group}/",))
    assert want and all(k.startswith(f"{group}/") for k in got)
    differ = sorted(k for k in want.keys() | got.keys() if want.get(k) != got.get(k))
    assert not differ, (f"{len(differ)} golden outputs changed (kept in {tmp_path}); if on "
                        f"purpose, run python tests/golden/corpus.py --write: {differ[:10]}")
