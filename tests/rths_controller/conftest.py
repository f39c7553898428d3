import pytest

from ctrl_beam import beam_model


@pytest.fixture
def beam():
    return beam_model()
