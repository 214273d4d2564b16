//! Fitting the morphable model to photographs (Blanz & Vetter 1999, §4): from 2D landmarks
//! and the photo, the shape, colour and expression coefficients and the rendering parameters
//! (camera, light), then the face's texture read from the photo.
//!
//! | file | what it computes |
//! |---|---|
//! | [`landmark_map`] | which model vertex each landmark of a file is (MediaPipe 468, iBUG 68, a map file) |
//! | [`camera`] | the fitted camera: projection to pixels, its Jacobian, the 3×4 matrix P, the renderer's camera |
//! | [`contour`] | silhouettes, for contour landmarks that slide along the outline |
//! | [`landmark_fit`] | stage 1: camera and shape from landmarks (Gold Standard camera, regularised least squares, Levenberg–Marquardt) |
//! | `landmark_system` | the normal equations of stage 1 (Gram blocks for an orthographic camera) |
//! | [`photo`] | the photo as linear RGB, sampled bilinearly |
//! | [`visibility`] | which vertices the photo shows (z-buffer, facing) |
//! | [`light_fit`] | light and colour coefficients from the photo by linear least squares |
//! | [`image_fit`] | stage 2, analysis-by-synthesis: everything refined against the photo (Levenberg–Marquardt, analytic gradients, coarse to fine) |
//! | [`texture`] | per-vertex texture from the photo, illumination divided out |
//! | [`texture_map`] | the same per texel of the model's texture coordinates: a texture map |
//! | [`face_fit`] | the whole fit of one face to one or more photos |
//! | [`loss_chart`] | the chart (SVG) of the losses per iteration |
//! | [`fit_file`] | the fit file (FIT.json) |
//! | [`overlay`] | the photo with the fitted face and both sets of landmarks drawn over it |
//! | [`rerender`] | the fitted face drawn anew (turned, relit) and pasted into the photo |
//!
//! Units: pixels in the photo (x right, y down, pixel centres at integers, as in point
//! files), model units in the model's frame, coefficients in standard deviations.

pub mod camera;
pub mod contour;
pub mod face_fit;
pub mod fit_file;
pub mod image_fit;
pub mod landmark_fit;
pub mod landmark_map;
mod landmark_system;
pub mod light_fit;
pub mod loss_chart;
pub mod overlay;
pub mod photo;
pub mod rerender;
pub mod texture;
pub mod texture_map;
pub mod visibility;

pub use camera::{CameraModel, FitCamera};
pub use face_fit::{fit_face, fit_face_with_progress, FaceFit, FitInput, FitOptions, ViewFit};
pub use fit_file::{fit_from_json, fit_to_json, FitFile, FitProvenance};
pub use image_fit::{fit_image, FitState, ImageFitOptions, LandmarkedPhoto};
pub use landmark_fit::{fit_landmarks, CameraKind, LandmarkFit, LandmarkFitOptions, LandmarkView};
pub use landmark_map::{Correspondence, LandmarkMap};
pub use photo::Photo;
pub use rerender::{composite, rerender, rerender_mapped, Rerender};
pub use texture_map::{extract_texture_map, TextureMap};

#[cfg(test)]
mod tests;
