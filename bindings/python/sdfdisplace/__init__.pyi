# Type stub of the sdfdisplace package (the native module sdfdisplace._native).
# Kept in step with bindings/*.cpp by tests/python/test_stub.py.
import os
from typing import Callable, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

_Vec3 = tuple[float, float, float] | Sequence[float] | npt.ArrayLike
_Path = str | os.PathLike[str]
_Progress = Callable[[float], bool | None] | Callable[[float, str], bool | None]

class Cancelled(RuntimeError): ...

class Material:
    def __init__(
        self,
        base_color: _Vec3 = (0.8, 0.8, 0.8),
        roughness: float = 0.5,
        metallic: float = 0.0,
        emission: _Vec3 = (0.0, 0.0, 0.0),
        base_color_texture: _Path | npt.ArrayLike | None = None,
        name: str = "",
        pass_index: int = 0,
        height_map: _Path | npt.ArrayLike | None = None,
        height_midlevel: float = 0.5,
        height_scale: float = 1.0,
        metallic_roughness_texture: _Path | npt.ArrayLike | None = None,
        emissive_texture: _Path | npt.ArrayLike | None = None,
        normal_texture: _Path | npt.ArrayLike | None = None,
        normal_scale: float = 1.0,
        alpha: float = 1.0,
        alpha_mode: str = "opaque",
        alpha_cutoff: float = 0.5,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def has_height_map(self) -> bool: ...
    @property
    def pass_index(self) -> int: ...
    @property
    def base_color(self) -> tuple[float, float, float]: ...
    @property
    def roughness(self) -> float: ...
    @property
    def metallic(self) -> float: ...
    @property
    def emission(self) -> tuple[float, float, float]: ...
    @property
    def base_color_texture(self) -> str | npt.NDArray[np.float32] | None: ...

class Light:
    @property
    def color(self) -> tuple[float, float, float]: ...
    @property
    def intensity(self) -> float: ...

class PointLight(Light):
    def __init__(
        self, position: _Vec3, color: _Vec3 = (1.0, 1.0, 1.0), intensity: float = 1.0, radius: float = 0.0
    ) -> None: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def radius(self) -> float: ...

class SpotLight(Light):
    def __init__(
        self,
        position: _Vec3,
        direction: _Vec3,
        color: _Vec3 = (1.0, 1.0, 1.0),
        intensity: float = 1.0,
        inner_cone: float = 0.0,
        outer_cone: float = 0.7853982,
        radius: float = 0.0,
    ) -> None: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def direction(self) -> tuple[float, float, float]: ...
    @property
    def inner_cone(self) -> float: ...
    @property
    def outer_cone(self) -> float: ...
    @property
    def radius(self) -> float: ...

class SunLight(Light):
    def __init__(
        self, direction: _Vec3, color: _Vec3 = (1.0, 1.0, 1.0), intensity: float = 1.0, angle: float = 0.0
    ) -> None: ...
    @property
    def direction(self) -> tuple[float, float, float]: ...
    @property
    def angle(self) -> float: ...

class AreaLight(Light):
    def __init__(
        self,
        position: _Vec3,
        u_axis: _Vec3,
        v_axis: _Vec3,
        color: _Vec3 = (1.0, 1.0, 1.0),
        intensity: float = 1.0,
        spread: float = 3.14159265,
    ) -> None: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def direction(self) -> tuple[float, float, float]: ...
    @property
    def u_axis(self) -> tuple[float, float, float]: ...
    @property
    def v_axis(self) -> tuple[float, float, float]: ...
    @property
    def spread(self) -> float: ...

class Camera:
    def __init__(
        self,
        position: _Vec3,
        look_at: _Vec3,
        up: _Vec3 = (0.0, 1.0, 0.0),
        fov_y_deg: float = 40.0,
        shift_x: float = 0.0,
        shift_y: float = 0.0,
        clip_near: float = 1e-4,
        clip_far: float = ...,
        projection: str = "perspective",
        ortho_scale: float = 6.0,
        aperture_radius: float = 0.0,
        focus_distance: float = 10.0,
        aperture_blades: int = 0,
        aperture_rotation: float = 0.0,
        aperture_ratio: float = 1.0,
    ) -> None: ...
    @staticmethod
    def from_matrix(
        matrix: npt.ArrayLike,
        fov_y_deg: float = 40.0,
        shift_x: float = 0.0,
        shift_y: float = 0.0,
        clip_near: float = 1e-4,
        clip_far: float = ...,
        projection: str = "perspective",
        ortho_scale: float = 6.0,
        aperture_radius: float = 0.0,
        focus_distance: float = 10.0,
        aperture_blades: int = 0,
        aperture_rotation: float = 0.0,
        aperture_ratio: float = 1.0,
    ) -> Camera: ...
    def matrix(self) -> npt.NDArray[np.float64]: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def look_at(self) -> tuple[float, float, float]: ...
    @property
    def up(self) -> tuple[float, float, float]: ...
    @property
    def fov_y_deg(self) -> float: ...
    @property
    def shift_x(self) -> float: ...
    @property
    def shift_y(self) -> float: ...
    @property
    def clip_near(self) -> float: ...
    @property
    def clip_far(self) -> float: ...
    @property
    def projection(self) -> str: ...
    @property
    def ortho_scale(self) -> float: ...
    @property
    def aperture_radius(self) -> float: ...
    @property
    def focus_distance(self) -> float: ...
    @property
    def aperture_blades(self) -> int: ...
    @property
    def aperture_rotation(self) -> float: ...
    @property
    def aperture_ratio(self) -> float: ...

class Scene:
    def __init__(self) -> None: ...
    @staticmethod
    def load(path: _Path) -> Scene: ...
    @staticmethod
    def default() -> Scene: ...
    def add_mesh(
        self,
        positions: npt.ArrayLike,
        indices: npt.ArrayLike,
        uvs: npt.ArrayLike | None = None,
        normals: npt.ArrayLike | None = None,
        transform: npt.ArrayLike | None = None,
        material: Material | None = None,
        material_ids: npt.ArrayLike | None = None,
        materials: Sequence[Material] | None = None,
        name: str = "",
        displaced: bool = True,
        visible_camera: bool = True,
        visible_shadow: bool = True,
        holdout: bool = False,
        pass_index: int = 0,
    ) -> int: ...
    def add_instance(self, mesh: int, transform: npt.ArrayLike) -> int: ...
    @property
    def instance_count(self) -> int: ...
    def add_light(self, light: Light) -> int: ...
    def clear_lights(self) -> None: ...
    @property
    def lights(self) -> list[Light]: ...
    def set_environment(
        self,
        color: _Vec3 | None = None,
        path: _Path | None = None,
        strength: float = 1.0,
        pixels: npt.ArrayLike | None = None,
        rotation: npt.ArrayLike | None = None,
    ) -> None: ...
    def set_camera(self, camera: Camera | None) -> None: ...
    @property
    def camera(self) -> Camera | None: ...
    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None: ...
    @property
    def triangle_count(self) -> int: ...
    @property
    def mesh_count(self) -> int: ...
    @property
    def material_count(self) -> int: ...
    @property
    def mesh_names(self) -> list[str]: ...
    @property
    def warnings(self) -> list[str]: ...

class Displacement:
    ops: tuple[str, ...]
    def __init__(
        self,
        op: str = "sinxyz",
        scale: float = 0.01,
        freq: float = 40.0,
        offset: float | None = None,
        octaves: int = 4,
        lacunarity: float = 2.0,
        gain: float = 0.5,
        seed: int = 0,
        space: str = "world",
        height_map: _Path | npt.ArrayLike | None = None,
        midlevel: float = 0.5,
    ) -> None: ...
    @property
    def op(self) -> str: ...
    @property
    def scale(self) -> float: ...
    @property
    def freq(self) -> float: ...
    @property
    def offset(self) -> float: ...
    @property
    def octaves(self) -> int: ...
    @property
    def lacunarity(self) -> float: ...
    @property
    def gain(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def space(self) -> str: ...
    @property
    def midlevel(self) -> float: ...
    @property
    def has_height_map(self) -> bool: ...
    @property
    def bound(self) -> float: ...
    @property
    def lipschitz(self) -> float: ...
    def evaluate(
        self, points: npt.ArrayLike, gradient: bool = False
    ) -> npt.NDArray[np.float32] | tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...

class RenderSettings:
    width: int
    height: int
    spp: int
    bounces: int
    threads: int
    seed: int
    mode: str
    de: str
    strategy: str
    device: str
    """'embree', 'portable', 'cuda' or 'metal'."""
    default_light: str
    """'auto', 'on' or 'off': the default sun and sky."""
    texture_mode: str
    """'hit' or 'centroid': material textures at every hit, or once per triangle."""
    smooth_shading: bool
    max_edge: float
    compact_shell: bool
    """One shell piece per face: less memory and a faster build, slower tall displacement."""
    lazy_build: bool
    """Trace each region through its triangles' own fields until building its shell pieces pays (Embree); False: all built first."""
    time_limit: float
    transparent_background: bool
    film_transparent: bool
    region: tuple[float, float, float, float] | None
    """Crop window (x0, x1, y0, y1), fractions, y from the top; pixels ceil(W*x0) .. ceil(W*x1)-1."""
    pixel_region: tuple[int, int, int, int] | None
    """(x0, y0, x1, y1) integer pixels, ends exclusive, y from the top. Setting one clears the other."""
    filter: str
    filter_width: float
    exposure: float
    mist_start: float
    mist_depth: float
    mist_falloff: str
    def __init__(
        self,
        width: int = 640,
        height: int = 480,
        spp: int = 4,
        bounces: int = 4,
        mode: str = "sdf",
        de: str = "triangle",
        seed: int = 0,
        threads: int = 0,
        strategy: str | None = None,
        smooth_shading: bool = True,
        max_edge: float = 0.0,
        time_limit: float = 0.0,
        transparent_background: bool = False,
        region: tuple[float, float, float, float] | None = None,
        pixel_region: tuple[int, int, int, int] | None = None,
        filter: str = "box",
        filter_width: float = 1.0,
        exposure: float = 0.0,
        mist_start: float = 5.0,
        mist_depth: float = 25.0,
        mist_falloff: str = "quadratic",
        film_transparent: bool = False,
        device: str = "embree",
        default_light: str = "auto",
        texture_mode: str = "hit",
        compact_shell: bool = False,
        lazy_build: bool = True,
    ) -> None: ...

class Image:
    @staticmethod
    def from_color(color: npt.ArrayLike) -> Image: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def x_offset(self) -> int:
        """Column of the full image where the arrays start (0 unless a region was rendered)."""
    @property
    def y_offset(self) -> int:
        """Row of the full image (from the top) where the arrays start."""
    @property
    def full_width(self) -> int:
        """Width of the full image the data window belongs to."""
    @property
    def full_height(self) -> int:
        """Height of the full image the data window belongs to."""
    @property
    def data_window(self) -> tuple[int, int, int, int]:
        """(x0, y0, x1, y1): the pixels the arrays hold, ends exclusive."""
    @property
    def full_size(self) -> tuple[int, int]:
        """(W, H) of the full image."""
    @property
    def color(self) -> npt.NDArray[np.float32]: ...
    @property
    def depth(self) -> npt.NDArray[np.float32] | None: ...
    @property
    def normal(self) -> npt.NDArray[np.float32] | None: ...
    @property
    def albedo(self) -> npt.NDArray[np.float32] | None: ...
    @property
    def prim_id(self) -> npt.NDArray[np.int32] | None: ...
    @property
    def position(self) -> npt.NDArray[np.float32] | None: ...
    @property
    def shading_normal(self) -> npt.NDArray[np.float32] | None: ...
    @property
    def emission(self) -> npt.NDArray[np.float32] | None: ...
    @property
    def object_index(self) -> npt.NDArray[np.int32] | None: ...
    @property
    def material_index(self) -> npt.NDArray[np.int32] | None: ...
    @property
    def mist(self) -> npt.NDArray[np.float32] | None: ...
    @property
    def stats(self) -> dict[str, float | int | bool | list[str] | dict[str, float]]: ...
    def save(self, path: _Path) -> None: ...

class Tracer:
    def __init__(
        self,
        scene: Scene,
        displacement: Displacement,
        mode: str = "sdf",
        de: str = "triangle",
        strategy: str | None = None,
        device: str = "embree",
    ) -> None: ...
    @property
    def device(self) -> str: ...
    def intersect(
        self,
        origins: npt.ArrayLike,
        directions: npt.ArrayLike,
        tmin: float = 0.0,
        tmax: float | npt.ArrayLike = ...,
    ) -> dict[str, npt.NDArray[np.float32] | npt.NDArray[np.int32]]: ...
    def triangles(self) -> npt.NDArray[np.float32]: ...
    @property
    def prim_count(self) -> int: ...
    @property
    def bvh_bytes(self) -> int: ...
    @property
    def primitive_bytes(self) -> int: ...
    @property
    def warnings(self) -> list[str]: ...

class Renderer:
    """Build once, render many: the scene packed and its BVH built once, then frames with other
    per-frame settings, a camera override or updated shading without a rebuild."""
    def __init__(
        self,
        scene: Scene,
        displacement: Displacement | None = None,
        settings: RenderSettings | None = None,
        progress: _Progress | None = None,
    ) -> None:
        """Packs the scene and builds the BVH (cancellable through progress: raises Cancelled)."""
    def render(
        self,
        settings: RenderSettings | None = None,
        progress: _Progress | None = None,
        preview: Callable[[Image], None] | None = None,
        preview_interval: float = 2.0,
        keep_partial: bool = False,
        camera: Camera | None = None,
    ) -> Image:
        """One frame; build fields of settings must equal the construction's (ValueError)."""
    def update_shading(self, scene: Scene) -> None:
        """New materials, lights, environment and camera from a scene with the same triangles
        (and, under a height map, the same UVs); ValueError 'geometry changed' otherwise."""
    @property
    def build_seconds(self) -> float:
        """Seconds the construction took."""
    @property
    def prim_count(self) -> int:
        """Packed primitives."""
    @property
    def warnings(self) -> list[str]:
        """Packing and scene-proportion warnings."""

def render(
    scene: Scene,
    settings: RenderSettings | None = None,
    displacement: Displacement | None = None,
    progress: _Progress | None = None,
    preview: Callable[[Image], None] | None = None,
    preview_interval: float = 2.0,
    keep_partial: bool = False,
) -> Image:
    """Renderer(scene, displacement, settings).render(settings, progress, preview, ...)."""
def intersect(
    scene: Scene,
    displacement: Displacement,
    origins: npt.ArrayLike,
    directions: npt.ArrayLike,
    tmax: float | npt.ArrayLike = ...,
    mode: str = "sdf",
    de: str = "triangle",
    strategy: str | None = None,
    tmin: float = 0.0,
    device: str = "embree",
) -> dict[str, npt.NDArray[np.float32] | npt.NDArray[np.int32]]: ...

def compiled_devices() -> list[str]: ...
