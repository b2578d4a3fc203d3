"""The malformed-scene corpus (tests/data/bad, made by scripts/make_bad_corpus.py)
through the Python module: every broken file raises ValueError or OSError with a
one-line message naming the file and what is wrong; the warning cases load and
report the expected warning in Scene.warnings."""
import json
import pathlib

import pytest

import sdfdisplace as sd

CORPUS = pathlib.Path(__file__).resolve().parent.parent / "data" / "bad"
EXPECTED = json.loads((CORPUS / "expected.json").read_text())


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_file(name):
    path = CORPUS / name
    expect = EXPECTED[name]
    if "error" in expect:
        with pytest.raises((ValueError, OSError)) as info:
            sd.Scene.load(path)
        assert not isinstance(info.value, FileNotFoundError)
        message = info.value.args[0] if info.value.args else str(info.value)
        assert str(path) in message
        assert expect["error"] in message
        assert "\n" not in message
    else:
        scene = sd.Scene.load(str(path))
        if "warning" in expect:
            assert any(expect["warning"] in w for w in scene.warnings), scene.warnings


def test_error_text_is_what_str_shows():
    with pytest.raises(OSError) as info:
        sd.Scene.load(CORPUS / "cycle.gltf")
    assert "the node graph has a cycle" in str(info.value)


def test_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        sd.Scene.load(tmp_path / "nope.glb")


def test_corpus_is_not_empty():
    assert len(EXPECTED) >= 60
