import pytest

from peer import ScriptedBoard


@pytest.fixture
def board():
    b = ScriptedBoard()
    yield b
    b.close()
