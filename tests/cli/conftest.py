"""Fixtures of the command-line corpus (helpers: cli_helpers.py)."""

import pytest

from cli_helpers import Cli


@pytest.fixture
def cli(capsys):
    return Cli(capsys)
