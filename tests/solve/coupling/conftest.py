"""Co-simulation tests run with floating-point errors raised."""

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _no_float_warnings():
    with np.errstate(all="raise"):
        yield
