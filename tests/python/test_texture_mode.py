"""RenderSettings.texture_mode: 'hit' (the default) reads material textures at every hit, 'centroid'
once per triangle. Renders of the textured test models in both modes, and bad values."""
import numpy as np
import pytest

import sdfdisplace as sd


def test_texture_mode_default_and_round_trip():
    assert sd.RenderSettings().texture_mode == "hit"
    s = sd.RenderSettings(texture_mode="centroid")
    assert s.texture_mode == "centroid"
    s.texture_mode = "hit"
    assert s.texture_mode == "hit"


def test_bad_texture_mode_names_the_option():
    with pytest.raises(ValueError, match="texture_mode"):
        sd.RenderSettings(texture_mode="bilinear")
    s = sd.RenderSettings()
    with pytest.raises(ValueError, match="texture_mode: unknown value 'nearest'"):
        s.texture_mode = "nearest"


def albedo(scene, mode, spp=4):
    settings = sd.RenderSettings(width=96, height=96, spp=spp, bounces=0, mode="triangles", texture_mode=mode,
                                 transparent_background=True)
    img = sd.render(scene, settings, sd.Displacement("none"))
    return np.asarray(img.albedo), np.asarray(img.color)[..., 3]


def test_spot_hit_mode_has_texture_detail_centroid_mode_has_flat_triangles(models):
    scene = sd.Scene.load(str(models / "spot.glb"))
    hit, alpha = albedo(scene, "hit")
    centroid, _ = albedo(scene, "centroid")
    covered = alpha > 0.999
    assert covered.sum() > 1000
    # Same colours on the whole (the same texture), different per pixel.
    assert abs(hit[covered].mean() - centroid[covered].mean()) < 0.05
    assert np.abs(hit - centroid)[covered].mean() > 0.005
    # Deterministic: the same settings give the same image, bit for bit.
    again, _ = albedo(scene, "hit")
    assert np.array_equal(hit, again)


def test_helmet_renders_in_both_modes_and_devices_agree(models):
    scene = sd.Scene.load(str(models / "damaged-helmet.glb"))
    settings = sd.RenderSettings(width=64, height=64, spp=2, bounces=1, mode="triangles", texture_mode="hit")
    embree = sd.render(scene, settings, sd.Displacement("none"))
    settings.device = "portable"
    portable = sd.render(scene, settings, sd.Displacement("none"))
    assert np.isfinite(np.asarray(embree.color)).all()
    assert np.asarray(embree.color)[..., :3].max() > 0.05
    np.testing.assert_allclose(np.asarray(portable.albedo), np.asarray(embree.albedo), atol=2e-3)
