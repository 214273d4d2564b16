"""Type stubs of morphkit's native module (re-exported by `morphkit`).

Units: image coordinates are pixels (x right, y down, the top-left pixel's centre at
(0, 0)); angles in degrees unless named *_rad; face shapes in the model's units
(FaceModel.units, "cm" for the synthetic faces); colours in [0, 1].
"""

from os import PathLike
from typing import Any, Callable, Iterable, Iterator, Literal, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Image = npt.NDArray[Any]  # [h, w] or [h, w, c] uint8 | uint16 | float32
Points = npt.ArrayLike  # [n, 2] pixels
Path = Union[str, PathLike[str]]
Progress = Optional[Callable[[int], Any]]

class InputError(ValueError):
    """Bad input: the library's message (a file, line or value and what was expected)."""

WarpMethod = Literal["affine", "tps", "mls-affine", "mls-similarity", "mls-rigid"]
Interp = Literal["nearest", "bilinear", "bicubic"]

def triangulate(points: Points, method: Literal["delaunay", "naive", "flip"] = "delaunay") -> npt.NDArray[np.uint32]: ...
def quality(points: Points, triangles: ArrayLike) -> dict[str, Any]: ...
def compare(points: Points, a: ArrayLike, b: ArrayLike) -> tuple[int, Optional[tuple[int, float, float]]]: ...
def warp(
    image: Image,
    src: Points,
    dst: Points,
    method: WarpMethod = "affine",
    interp: Interp = "bilinear",
    outside: Optional[Literal["anchor", "extend", "transparent"]] = None,
    antialias: bool = False,
    tolerance: float = 0.05,
    regularization: float = 0.0,
) -> Image: ...
def cage_warp(
    image: Image,
    cage: Points,
    moved: Points,
    coords: Literal["mvc", "green"] = "mvc",
    outside: Optional[Literal["extend", "transparent", "keep"]] = None,
    interp: Interp = "bilinear",
    antialias: bool = False,
    tolerance: float = 0.05,
) -> Image: ...
def morph(a: Image, b: Image, pa: Points, pb: Points, t: float, method: WarpMethod = "affine", interp: Interp = "bilinear") -> Image: ...

class MorphFrames(Iterator[Image]):
    def __iter__(self) -> MorphFrames: ...
    def __next__(self) -> Image: ...
    def __len__(self) -> int: ...

def morph_frames(
    a: Image,
    b: Image,
    pa: Points,
    pb: Points,
    frames: int = 30,
    times: Optional[Sequence[float]] = None,
    method: WarpMethod = "affine",
    interp: Interp = "bilinear",
) -> MorphFrames: ...
def average(images: Sequence[Image], points: Sequence[Points], method: WarpMethod = "affine") -> tuple[Image, npt.NDArray[np.float64]]: ...
def read_image(path: Path) -> Image: ...
def write_image(path: Path, image: Image) -> None: ...
def write_video(path: Path, frames: Iterable[Image], delay_ms: int = 40) -> int: ...
def read_mesh(path: Path) -> dict[str, Any]: ...
def mesh_info(vertices: ArrayLike, triangles: ArrayLike) -> dict[str, Any]: ...
def primitive(
    shape: Literal["icosphere", "torus", "box"],
    subdivisions: int = 3,
    radius: float = 1.0,
    major: float = 1.0,
    minor: float = 0.25,
    nu: int = 48,
    nv: int = 24,
    size: float = 1.0,
) -> dict[str, Any]: ...
def write_mesh(path: Path, vertices: ArrayLike, triangles: ArrayLike, colors: Optional[ArrayLike] = None) -> list[str]: ...

class Lattice:
    def __init__(
        self,
        lo: Sequence[float],
        hi: Sequence[float],
        divisions: Optional[Sequence[int]] = None,
        basis: Literal["bernstein", "bspline"] = "bernstein",
        margin: float = 0.0,
    ) -> None: ...
    @staticmethod
    def from_json(text: str, name: str = "lattice") -> Lattice: ...
    def to_json(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def basis(self) -> str: ...
    @property
    def divisions(self) -> tuple[int, int, int]: ...
    @property
    def control_points(self) -> npt.NDArray[np.float64]: ...
    def move(self, selection: str, by: Sequence[float]) -> Lattice: ...
    def drag(self, points: ArrayLike, targets: ArrayLike, keep_boundary: bool = False) -> tuple[Lattice, float]: ...
    def preserve_volume(
        self, vertices: ArrayLike, triangles: ArrayLike, target: Optional[float] = None, tolerance: float = 1e-4
    ) -> tuple[Lattice, dict[str, Any]]: ...

@overload
def ffd(points: ArrayLike, lattice: Lattice, jacobian: Literal[False] = False, progress: Progress = None) -> npt.NDArray[np.float64]: ...
@overload
def ffd(
    points: ArrayLike, lattice: Lattice, jacobian: Literal[True], progress: Progress = None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

def ffd_warp(
    image: Image,
    lattice: Union[Lattice, Sequence[Lattice]],
    interp: Interp = "bilinear",
    tolerance: float = 0.05,
    antialias: bool = False,
) -> Image: ...

class Binding:
    def deform(self, cage_vertices: ArrayLike) -> npt.NDArray[np.float64]: ...
    @property
    def coords(self) -> str: ...
    @property
    def points(self) -> int: ...
    def save(self, path: Path) -> None: ...
    @staticmethod
    def load(path: Path) -> Binding: ...

def bind(
    points: ArrayLike,
    cage_vertices: ArrayLike,
    cage_triangles: ArrayLike,
    coords: Literal["mvc", "green"] = "mvc",
    progress: Progress = None,
) -> Binding: ...
def make_cage(
    vertices: ArrayLike,
    triangles: Optional[ArrayLike] = None,
    faces: Optional[int] = None,
    box: Optional[int] = None,
    margin: float = 0.02,
    resolution: Optional[int] = None,
) -> dict[str, npt.NDArray[Any]]: ...
def render(
    vertices: ArrayLike,
    triangles: ArrayLike,
    colors: Optional[ArrayLike] = None,
    width: int = 512,
    height: int = 512,
    yaw: float = 0.0,
    pitch: float = 0.0,
    roll: float = 0.0,
    projection: Literal["orthographic", "perspective"] = "orthographic",
    fov_y_deg: float = 30.0,
    fill: float = 0.9,
    ambient: Optional[Sequence[float]] = None,
    lights: Optional[Sequence[tuple[Sequence[float], Sequence[float]]]] = None,
    background: tuple[float, float, float] = (0.0, 0.0, 0.0),
    supersample: int = 1,
    shadows: bool = False,
    cull: bool = True,
    camera: Optional[dict[str, Any]] = None,
) -> dict[str, npt.NDArray[Any]]: ...

def composite(photo: Image, layer: Image, feather_px: Optional[float] = None) -> Image: ...

class FaceModel:
    @staticmethod
    def load(path: Path) -> FaceModel: ...
    @property
    def num_vertices(self) -> int: ...
    @property
    def num_components(self) -> tuple[int, int, int]: ...
    @property
    def triangles(self) -> npt.NDArray[np.uint32]: ...
    @property
    def landmarks(self) -> list[int]: ...
    @property
    def units(self) -> str: ...
    @staticmethod
    def build(
        faces: Sequence[ArrayLike],
        triangles: ArrayLike,
        colors: Optional[Sequence[ArrayLike]] = None,
        components: Optional[int] = None,
        variance: Optional[float] = None,
        landmarks: Optional[int] = None,
        units: str = "cm",
        align: bool = True,
        progress: Progress = None,
    ) -> FaceModel: ...
    def save(self, path: Path) -> None: ...
    def edit(
        self,
        direction: Union[dict[str, Any], Path],
        amount: float,
        shape: Optional[ArrayLike] = None,
        color: Optional[ArrayLike] = None,
        expression: Optional[ArrayLike] = None,
    ) -> dict[str, npt.NDArray[np.float64]]: ...
    @staticmethod
    def import_bfm(path: Path, units: Literal["mm", "cm", "m"] = "mm") -> FaceModel: ...
    def sample(self, seed: int = 0, sigma: float = 1.0) -> dict[str, npt.NDArray[np.float64]]: ...
    def instance(
        self, shape: Optional[ArrayLike] = None, color: Optional[ArrayLike] = None, expression: Optional[ArrayLike] = None
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def project(self, vertices: ArrayLike, colors: Optional[ArrayLike] = None, prior: float = 0.0) -> dict[str, Any]: ...

def synth_faces(count: int = 200, seed: int = 1, subdivisions: int = 3) -> dict[str, Any]: ...
def attribute_direction(model: FaceModel, faces: list[Any], labels: Sequence[float], attribute: str = "attribute") -> dict[str, Any]: ...
def landmarks(image: Image) -> list[dict[str, Any]]: ...
def fit(
    model: FaceModel,
    image: Image,
    landmarks: Optional[Points] = None,
    stage: Literal["full", "landmarks"] = "full",
    iterations: Optional[int] = None,
    prior: Optional[float] = None,
    progress: Progress = None,
    texture_map_size: Optional[int] = None,
) -> dict[str, Any]: ...
def read_manifest(path: Path, output_dir: Optional[Path] = None) -> list[dict[str, Any]]: ...
def run_job(job: dict[str, Any], manifest: str = "manifest") -> Literal["done", "skipped"]: ...
