import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: third-party data lives beside the repository, never inside it
SHARED = Path(os.environ.get("LLMGPBT_SHARED", REPO.parent / "shared"))


@pytest.fixture
def shared_data() -> Path:
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip(f"shared data not found at {data} (set LLMGPBT_SHARED)")
    return data
