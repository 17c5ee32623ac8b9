"""The golden corpus: a refactor leaves every output byte-identical.

A change that alters pictures on purpose regenerates the corpus with
``python tests/golden/corpus.py --write`` and says so in its commit message.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import corpus  # noqa: E402


def test_every_golden_output_is_byte_identical(tmp_path):
    want = json.loads(corpus.HASHES.read_text())
    got = corpus.compute(tmp_path)
    assert len(want) >= 80  # 19 styles x 4 scenes and the command-line cases
    differ = sorted(k for k in want.keys() | got.keys() if want.get(k) != got.get(k))
    assert not differ, (f"{len(differ)} golden outputs changed (kept in {tmp_path}); if on "
                        f"purpose, run python tests/golden/corpus.py --write: {differ[:10]}")
