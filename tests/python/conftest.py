"""pytest set-up for the sdfdisplace Python tests.

The package is imported from the build tree: $SDF_PYTHONPATH if set (ctest sets it), else
<repo>/build/python. Test models are read in place from $SDF_MODELS_DIR or
<repo>/../shared/data/models (never copied).
"""
import os
import pathlib
import sys

import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent.parent
sys.path.insert(0, os.environ.get("SDF_PYTHONPATH", str(REPO / "build" / "python")))

import sdfdisplace as sd  # noqa: E402

MODELS = pathlib.Path(os.environ.get("SDF_MODELS_DIR", str(REPO.parent / "shared" / "data" / "models")))


@pytest.fixture
def models():
    if not MODELS.is_dir():
        pytest.skip(f"test models not found at {MODELS}")
    return MODELS


@pytest.fixture
def tiny():
    """Render settings small enough for a test: 64x48, 1 sample."""
    return sd.RenderSettings(width=64, height=48, spp=1, bounces=1)


def quad_arrays(size=1.0, z=0.0):
    """A square in the z = const plane, centred on the origin, as two triangles (float32 / int32)."""
    h = size / 2
    positions = np.array([[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]], dtype=np.float32)
    indices = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
    return positions, indices


@pytest.fixture
def quad_scene():
    """A unit quad facing +Z, seen by a camera on +Z, lit by a sun."""
    scene = sd.Scene()
    scene.add_mesh(*quad_arrays())
    scene.set_camera(sd.Camera(position=(0, 0, 3), look_at=(0, 0, 0)))
    scene.add_light(sd.SunLight(direction=(0, 0, -1), intensity=2.0))
    return scene
