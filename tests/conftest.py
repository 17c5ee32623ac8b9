"""Shared fixtures. Plain helpers (scenes, rendering, SVG parsing) are in helpers.py."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from helpers import SHARED

# Tests never pick up plugins installed in the environment; they register theirs explicitly.
os.environ["STYLEKIT_DISABLE_PLUGIN_AUTOLOAD"] = "1"

#: set to 1 (CI's .ci/run does) to make a missing ../shared a failure instead of a skip
REQUIRE_SHARED = "STYLEKIT_REQUIRE_SHARED"


@pytest.fixture(scope="session")
def manager():
    from stylekit.manager import load_manager
    return load_manager()


@pytest.fixture
def shared() -> Path:
    """The shared data folder (models, oracle, peers) beside the repository.

    A clone on its own has none: the test is skipped, unless STYLEKIT_REQUIRE_SHARED=1
    (CI), where a missing folder fails it."""
    if SHARED.is_dir():
        return SHARED
    why = f"needs the shared data folder ../shared (models, oracle), not found at {SHARED}"
    if os.environ.get(REQUIRE_SHARED) == "1":
        pytest.fail(f"{why}; {REQUIRE_SHARED}=1 requires it")
    pytest.skip(f"{why}; set {REQUIRE_SHARED}=1 to make that a failure")


def _ci_installs_chromium() -> bool:
    """Where .ci/run installs chromium itself (Debian, apt-get, root): a missing browser
    there is a broken setup, not a reason to skip."""
    return Path("/etc/debian_version").exists() and shutil.which("apt-get") is not None \
        and os.geteuid() == 0


@pytest.fixture
def browser() -> str:
    """Debian's headless chromium: skipped where .ci/run would not install it, a failure
    where it would."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if _ci_installs_chromium():
            pytest.fail("chromium is missing on a machine where .ci/run installs it "
                        "(apt-get install chromium)")
        pytest.skip("needs a headless chromium; .ci/run installs it on Debian")
    return exe
