"""RenderSettings.default_light: emission alone does not count as a scene's lighting."""
import numpy as np
import pytest

import sdfdisplace as sd
from conftest import quad_arrays


def test_default_light_round_trips_and_rejects_unknown_names():
    s = sd.RenderSettings(default_light="off")
    assert s.default_light == "off"
    assert sd.RenderSettings().default_light == "auto"
    s.default_light = "on"
    assert s.default_light == "on"
    with pytest.raises(ValueError, match="default_light: unknown value 'sometimes'"):
        s.default_light = "sometimes"


def emissive_scene():
    """A grey floor and a glowing panel above it: no lights, no environment."""
    scene = sd.Scene()
    p, i = quad_arrays(4.0)
    scene.add_mesh(p, i, material=sd.Material(base_color=(0.5, 0.5, 0.5)))
    p2, i2 = quad_arrays(0.5, z=1.0)
    scene.add_mesh(p2, i2, material=sd.Material(base_color=(0.0, 0.0, 0.0), emission=(3.0, 3.0, 3.0)))
    return scene


def test_emission_alone_gets_the_default_light():
    scene = emissive_scene()
    s = sd.RenderSettings(width=48, height=36, spp=2, bounces=2, mode="triangles")
    auto = sd.render(scene, s).color[..., :3].mean()
    s.default_light = "off"
    off = sd.render(scene, s).color[..., :3].mean()
    assert auto > 2.0 * off > 0.0
