from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"


@pytest.fixture
def scripted_text() -> str:
    return (FIXTURES / "scripted.yaml").read_text()
