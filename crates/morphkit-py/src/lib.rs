//! The Python module `morphkit._native` (re-exported as `morphkit`): every job of the
//! library as one call on numpy arrays.
//!
//! This crate only converts: numpy arrays and Python values in, the library call with the
//! GIL released, numpy arrays out. It has no logic of its own. Bad input — the library's
//! errors, and wrong dtypes or shapes — raises `morphkit.InputError` (a `ValueError`) with
//! the library's message. Long calls take an optional `progress` callable, called with the
//! number of items (points, iterations, frames) just finished, so `tqdm(...).update` fits.

use morphkit::cage::{Cage2, CageOutside, CageWarp, Coordinates2, Green2, MeanValue2};
use morphkit::geom::Point2;
use morphkit::raster::image_warp::{Warp, WarpSettings};
use morphkit::raster::{Image, ImageView, Interpolation, Sample};
use morphkit::warp::{ControlPoints, Method, Outside};
use numpy::{
    Element, IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

pyo3::create_exception!(
    morphkit,
    InputError,
    PyValueError,
    "Bad input to a morphkit call: a malformed file, a value out of range, a wrong dtype or shape. The message is the library's."
);

/// An InputError with `e`'s message.
fn input(e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(e.to_string())
}

#[macro_use]
mod arrays;
mod batches;
mod cages;
mod faces;
mod image_files;
mod image_warps;
mod lattices;
mod meshes;
mod morphs;
mod progress;
mod rendering;
mod triangulations;
use arrays::*;
use batches::*;
use cages::*;
use faces::*;
use image_files::*;
use image_warps::*;
use lattices::*;
use meshes::*;
use morphs::*;
use progress::*;
use rendering::*;
use triangulations::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(triangulate, m)?)?;
    m.add_function(wrap_pyfunction!(quality, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(warp, m)?)?;
    m.add_function(wrap_pyfunction!(cage_warp, m)?)?;
    m.add_function(wrap_pyfunction!(morph, m)?)?;
    m.add_function(wrap_pyfunction!(morph_frames, m)?)?;
    m.add_function(wrap_pyfunction!(average, m)?)?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(write_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(primitive, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_info, m)?)?;
    m.add_function(wrap_pyfunction!(ffd, m)?)?;
    m.add_function(wrap_pyfunction!(bind, m)?)?;
    m.add_function(wrap_pyfunction!(make_cage, m)?)?;
    m.add_function(wrap_pyfunction!(ffd_warp, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(composite, m)?)?;
    m.add_function(wrap_pyfunction!(attribute_direction, m)?)?;
    m.add_function(wrap_pyfunction!(synth_faces, m)?)?;
    m.add_function(wrap_pyfunction!(landmarks, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(read_image, m)?)?;
    m.add_function(wrap_pyfunction!(write_image, m)?)?;
    m.add_function(wrap_pyfunction!(write_video, m)?)?;
    m.add_function(wrap_pyfunction!(read_manifest, m)?)?;
    m.add_function(wrap_pyfunction!(run_job, m)?)?;
    m.add_class::<Lattice>()?;
    m.add_class::<Binding>()?;
    m.add_class::<FaceModel>()?;
    m.add_class::<MorphFrames>()?;
    Ok(())
}
