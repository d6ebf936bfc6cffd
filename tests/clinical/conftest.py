from pathlib import Path

import pytest

from cosim.clinical import cohort

REPO = Path(__file__).resolve().parents[2]
BUNDLED = REPO / "data" / "cohort" / "synthetic_cohort.csv"


@pytest.fixture(scope="session")
def bundled():
    return cohort.load(BUNDLED)
