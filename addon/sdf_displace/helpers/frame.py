"""The pixels a final render produces, without bpy: the image size and the render region.

Blender renders resolution x percentage pixels; with Output > Render Region (use_border) only
the region, whose pixel bounds are int(border * size) with y counted from the BOTTOM, as
Blender's render pipeline computes them (render_init_from_main). The render result Blender
hands the engine is the region's size, cropped or not (Blender itself pastes an uncropped
region back into the full frame), so the engine always renders just the region.
"""
import numpy as np

from . import units


class FrameError(ValueError):
    pass


class Frame:
    """width, height: the full image; region: (x0, y0, x1, y1) in its pixels, exclusive ends,
    y from the TOP (the native renderer's pixel_region); size: the region's (w, h)."""

    def __init__(self, resolution_x, resolution_y, percentage, border=None):
        self.width, self.height = units.render_size(resolution_x, resolution_y, percentage)
        if border is None:
            self.region = (0, 0, self.width, self.height)
        else:
            min_x, max_x, min_y, max_y = (float(v) for v in border)
            x0, x1 = int(min_x * self.width), int(max_x * self.width)
            yb0, yb1 = int(min_y * self.height), int(max_y * self.height)  # from the bottom
            if x1 <= x0 or yb1 <= yb0:
                raise FrameError("the render region (x %.3f-%.3f, y %.3f-%.3f of %d x %d pixels) covers no pixel"
                                 % (min_x, max_x, min_y, max_y, self.width, self.height))
            self.region = (x0, self.height - yb1, x1, self.height - yb0)

    @classmethod
    def from_render_settings(cls, rd):
        border = (rd.border_min_x, rd.border_max_x, rd.border_min_y, rd.border_max_y) if rd.use_border else None
        return cls(rd.resolution_x, rd.resolution_y, rd.resolution_percentage, border)

    @property
    def size(self):
        x0, y0, x1, y1 = self.region
        return x1 - x0, y1 - y0

    @property
    def is_full(self):
        return self.region == (0, 0, self.width, self.height)

    def crop(self, full):
        """The region's part of a full-frame (H, W, ...) array."""
        x0, y0, x1, y1 = self.region
        return full[y0:y1, x0:x1]

    def depth_cosines(self, camera):
        """(h, w) factors from ray distance to Blender's Depth (distance along the view axis) over
        the region: the pixel centres' cosines for a perspective camera, 1 for orthographic
        (parallel rays) and panoramic cameras (Cycles writes the ray distance there)."""
        if camera.get("projection", "perspective") != "perspective":
            w, h = self.size
            return np.ones((h, w), dtype=np.float32)
        full = units.pixel_cosines(self.width, self.height, camera["tan_half_fov_y"], camera["shift_x"],
                                   camera["shift_y"])
        return self.crop(full)
