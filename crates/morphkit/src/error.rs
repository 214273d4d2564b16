//! One error type for the whole library, gathered from the typed error of each module.
//!
//! Every module returns its own `thiserror` enum (its messages name the file, line or value
//! and what was expected); [`Error`] wraps any of them, so a caller can hold one type, and
//! [`Error::is_input`] / [`is_input_error`] tell a front end whether the error is about the
//! caller's input (the CLI's exit code 2) rather than a failure of morphkit. The list of
//! module errors is written once, in the `errors!` invocation below.

/// Declares [`Error`] with one variant per module error, and [`is_input_error`] over the
/// same list.
macro_rules! errors {
    ($($(#[$doc:meta])* $variant:ident($ty:ty)),* $(,)?) => {
        /// Every error the library returns.
        #[derive(Debug, thiserror::Error)]
        pub enum Error {
            $($(#[$doc])* #[error(transparent)] $variant(#[from] $ty),)*
        }

        impl Error {
            /// True when the error is about the caller's input (a malformed file, a value
            /// out of range, data the algorithm cannot take) — every error the library
            /// returns is: a failure of morphkit itself is a panic, a bug. A front end maps
            /// this to its "bad input" answer (the CLI's exit code 2).
            pub fn is_input(&self) -> bool {
                match self {
                    $(Error::$variant(_) => true,)*
                }
            }
        }

        /// True when `e` is one of the library's errors — the crate [`Error`] or any
        /// module's own error type — that [`Error::is_input`] counts as the caller's input.
        /// A front end walks an error's chain of causes with it.
        pub fn is_input_error(e: &(dyn std::error::Error + 'static)) -> bool {
            if let Some(e) = e.downcast_ref::<Error>() {
                return e.is_input();
            }
            $(e.is::<$ty>())||*
        }
    };
}

errors! {
    /// A point file.
    Points(crate::points::PointsError),
    /// Points that cannot be triangulated.
    Triangulation(crate::triangulation::TriangulationError),
    /// A triangulation file.
    Triangles(crate::triangulation::file::TrianglesError),
    /// An image file.
    Image(crate::raster::io::ImageIoError),
    /// Control points of a warp.
    Warp(crate::warp::WarpError),
    /// The inputs of a morph.
    Morph(crate::morph::MorphError),
    /// The inputs of an average.
    Average(crate::morph::AverageError),
    /// A lattice or its use.
    Ffd(crate::ffd::FfdError),
    /// A mesh file.
    Mesh(crate::mesh::MeshError),
    /// Render options or data.
    Render(crate::render::RenderError),
    /// A face model, its files or coefficients.
    Face(crate::face::FaceError),
    /// A cage, a binding or their files.
    Cage(crate::cage::CageError),
    /// Face detection and landmarks.
    Landmarks(crate::landmarks::LandmarkError),
    /// A job of a batch manifest.
    Batch(crate::batch::BatchError),
}
