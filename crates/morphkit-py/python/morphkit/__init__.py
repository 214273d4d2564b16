"""morphkit: warping, morphing and deforming images, meshes and faces, on numpy arrays.

Every function is one call of the Rust library (the same code as the ``morphkit`` command
line), run with the GIL released. Coordinates are image pixels: x to the right, y down,
the centre of the top-left pixel at (0, 0). Bad input raises :class:`InputError` (a
``ValueError``) with the library's message.

>>> import numpy as np, morphkit
>>> img = np.zeros((48, 64, 3), np.uint8)
>>> out = morphkit.warp(img, [[10, 10], [50, 12], [30, 40]], [[12, 9], [48, 14], [31, 38]])
>>> out.shape, out.dtype
((48, 64, 3), dtype('uint8'))
"""

from ._native import (
    Binding,
    FaceModel,
    InputError,
    Lattice,
    MorphFrames,
    __version__,
    attribute_direction,
    average,
    bind,
    cage_warp,
    compare,
    composite,
    ffd,
    ffd_warp,
    fit,
    landmarks,
    make_cage,
    mesh_info,
    morph,
    morph_frames,
    primitive,
    quality,
    read_image,
    read_manifest,
    read_mesh,
    render,
    run_job,
    synth_faces,
    triangulate,
    warp,
    write_image,
    write_mesh,
    write_video,
)

__all__ = [
    "Binding",
    "FaceModel",
    "InputError",
    "Lattice",
    "MorphFrames",
    "__version__",
    "attribute_direction",
    "average",
    "bind",
    "cage_warp",
    "compare",
    "composite",
    "ffd",
    "ffd_warp",
    "fit",
    "landmarks",
    "make_cage",
    "mesh_info",
    "morph",
    "morph_frames",
    "primitive",
    "quality",
    "read_image",
    "read_manifest",
    "read_mesh",
    "render",
    "run_job",
    "synth_faces",
    "triangulate",
    "warp",
    "write_image",
    "write_mesh",
    "write_video",
]
