"""Shared test fixtures: where the benchmark data lives."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

DATA = Path(os.environ.get("ARRANGE_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The shared benchmark instances (../shared/data beside the checkout)."""
    if not DATA.is_dir():
        pytest.fail(f"benchmark data not found at {DATA} (set ARRANGE_DATA)")
    return DATA
