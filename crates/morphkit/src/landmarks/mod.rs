//! Automatic face landmarks: every face in a photo, its box, score and 468-point mesh (or the
//! 68 iBUG points), found by MediaPipe's networks run in pure Rust (tract), offline.
//!
//! **Algorithm.** MediaPipe's face mesh pipeline (`face_landmark_front_cpu`, as
//! `FaceMesh(static_image_mode=True)` runs it), reproduced step by step:
//! - [`detector`]: BlazeFace (Bazarevsky et al., "BlazeFace: Sub-millisecond Neural Face
//!   Detection on Mobile GPUs", 2019) on the letterboxed image — SSD anchors, box and keypoint
//!   decoding, weighted non-maximum suppression;
//! - [`face_mesh`]: per face, a square ROI rotated by the eye keypoints and scaled 1.5×, the
//!   192 × 192 crop ([`crop`]) and the face mesh network (Kartynnik et al., "Real-time Facial
//!   Surface Geometry from Monocular Video on Mobile GPUs", 2019), mapped back to the image;
//!   optionally a second pass from the ROI of the first landmarks, as MediaPipe's video
//!   pipeline does;
//! - [`ibug68`]: the documented 468 → 68 correspondence.
//!
//! The networks (MediaPipe 0.10.14's, Apache-2.0, converted to ONNX) are embedded in the
//! library and checked against their SHA-256 when loaded ([`models`]). Load them once with
//! [`FaceLandmarker::new`] and reuse it for a batch; [`detect_faces`] and [`face_landmarks`]
//! use one shared, lazily loaded landmarker.
//!
//! Points are image pixels: x right, y down, pixel centres at integers (the crate's
//! convention). They agree with the Python `mediapipe` package to a normalised mean error
//! (mean distance / distance of the outer eye corners, points 33 and 263) of about 10⁻³ on
//! the test portraits.
//!
//! **Complexity.** One detector run per image (128² or 192² input) and one mesh run (192²)
//! per face and pass: a few milliseconds each; O(W·H) to convert the image to 8-bit RGB.
//!
//! **Failure modes.** No face (an empty list; [`FaceLandmarker::largest_face`] makes that
//! [`LandmarkError::NoFace`]); images under 32 pixels a side ([`LandmarkError::TooSmall`]);
//! the short-range detector misses faces under about a tenth of the longer image side (use
//! [`DetectorModel::FullRange`]); profile, upside-down or heavily occluded faces are missed
//! or their hidden points guessed. Grey images are read as RGB with equal channels, alpha is
//! ignored, 16-bit samples are rounded to 8 bits (the networks' input).
//!
//! ```no_run
//! use morphkit::landmarks::FaceLandmarker;
//! let img = morphkit::raster::io::read_image("portrait.jpg".as_ref()).unwrap();
//! let landmarker = FaceLandmarker::new().unwrap();
//! for face in landmarker.detect(&img).unwrap() {
//!     println!("{} at {:?}: nose tip {:?}", face.score, face.bbox, face.points[4]);
//! }
//! ```

pub mod crop;
pub mod detector;
pub mod face_mesh;
pub mod ibug68;
pub mod models;

pub use crop::Roi;
pub use detector::{Detection, DetectorModel};
pub use face_mesh::MESH_POINTS;
pub use ibug68::{ibug68, IBUG68_FROM_MESH};

use crate::geom::Point2;
use crate::raster::image::AnyImage;
use models::Network;
use std::sync::OnceLock;

/// The smallest image side the landmarker takes, in pixels.
pub const MIN_IMAGE_SIDE: usize = 32;

/// Why landmarks could not be found.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LandmarkError {
    #[error("embedded model {model} is altered: its SHA-256 is {actual}, expected {expected}")]
    Checksum {
        model: String,
        expected: String,
        actual: String,
    },
    #[error("model {model} failed: {message}")]
    Model { model: String, message: String },
    #[error("image is {width}×{height} pixels; face landmarks need at least {min}×{min}")]
    TooSmall {
        width: usize,
        height: usize,
        min: usize,
    },
    #[error("no face found")]
    NoFace,
}

/// A point scheme of the output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scheme {
    /// MediaPipe's 468 face-mesh vertices (vertices 0–467 of the canonical face).
    #[default]
    Mediapipe468,
    /// The iBUG 300-W 68 points (dlib's), through [`IBUG68_FROM_MESH`].
    Ibug68,
}

impl Scheme {
    /// "mediapipe468" or "ibug68".
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Mediapipe468 => "mediapipe468",
            Scheme::Ibug68 => "ibug68",
        }
    }
}

/// Options of a [`FaceLandmarker`]; the defaults are MediaPipe FaceMesh's.
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkOptions {
    /// Which BlazeFace network (short range, as FaceMesh).
    pub detector: DetectorModel,
    /// Minimum detection score (0.5, `min_detection_confidence`).
    pub min_detection_score: f32,
    /// Minimum face-presence score of the mesh (0.5, `min_tracking_confidence`).
    pub min_presence: f32,
    /// Run the mesh a second time on the ROI of the first landmarks (false, as
    /// `static_image_mode`; MediaPipe's video mode does this from frame to frame).
    pub recrop: bool,
}

impl Default for LandmarkOptions {
    fn default() -> Self {
        LandmarkOptions {
            detector: DetectorModel::ShortRange,
            min_detection_score: 0.5,
            min_presence: 0.5,
            recrop: false,
        }
    }
}

/// One face: its detection and its landmarks, in image pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// The detector's score, 0–1.
    pub score: f32,
    /// The mesh network's face-presence score, 0–1.
    pub presence: f32,
    /// The detection box, [left, top, right, bottom].
    pub bbox: [f64; 4],
    /// The detection, with its 6 keypoints.
    pub detection: Detection,
    /// The 468 mesh points.
    pub points: Vec<Point2>,
    /// Relative depth of each mesh point, pixels (smaller is nearer the camera).
    pub z: Vec<f64>,
    /// The crop the points came from (the last pass's).
    pub roi: Roi,
}

impl Face {
    /// The points in `scheme`: the 468 mesh points or the 68 iBUG points.
    pub fn points_in(&self, scheme: Scheme) -> Vec<Point2> {
        match scheme {
            Scheme::Mediapipe468 => self.points.clone(),
            Scheme::Ibug68 => ibug68(&self.points),
        }
    }

    /// The centres of the subject's right and left eye (the image's left eye first): the
    /// means of the mesh's eye-contour points 33, 133, 159, 145 and 263, 362, 386, 374.
    pub fn eye_centres(&self) -> [Point2; 2] {
        let mean = |ix: [usize; 4]| {
            let (sx, sy) = ix.iter().fold((0.0, 0.0), |(x, y), &i| {
                (x + self.points[i].x, y + self.points[i].y)
            });
            Point2 {
                x: sx / 4.0,
                y: sy / 4.0,
            }
        };
        [mean([33, 133, 159, 145]), mean([263, 362, 386, 374])]
    }

    /// Box area, pixels².
    pub fn area(&self) -> f64 {
        self.detection.area()
    }
}

/// An image as the networks take it: 8-bit RGB, interleaved.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgb8 {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl Rgb8 {
    /// The same pixels as a 3-channel [`Image`](crate::raster::Image).
    pub fn into_image(self) -> crate::raster::Image<u8> {
        crate::raster::Image {
            width: self.width,
            height: self.height,
            channels: 3,
            data: self.data,
        }
    }

    /// Grey and grey + alpha become three equal channels, alpha is dropped, 16-bit samples
    /// are rounded to 8 bits (v / 257).
    pub fn from_image(img: &AnyImage) -> Rgb8 {
        fn convert<T: Copy>(
            w: usize,
            h: usize,
            channels: usize,
            data: &[T],
            to8: impl Fn(T) -> u8,
        ) -> Rgb8 {
            let mut out = Vec::with_capacity(w * h * 3);
            for px in data.chunks_exact(channels) {
                match channels {
                    1 | 2 => {
                        let g = to8(px[0]);
                        out.extend_from_slice(&[g, g, g]);
                    }
                    _ => out.extend_from_slice(&[to8(px[0]), to8(px[1]), to8(px[2])]),
                }
            }
            Rgb8 {
                width: w,
                height: h,
                data: out,
            }
        }
        match img {
            AnyImage::U8(i) if i.channels == 3 => Rgb8 {
                width: i.width,
                height: i.height,
                data: i.data.clone(),
            },
            AnyImage::U8(i) => convert(i.width, i.height, i.channels, &i.data, |v| v),
            AnyImage::U16(i) => convert(i.width, i.height, i.channels, &i.data, |v| {
                ((u32::from(v) * 2 + 257) / 514) as u8
            }),
        }
    }
}

/// The networks, loaded once; detect faces and their landmarks in any number of images.
/// Read-only after loading: share it between threads by reference.
#[derive(Clone, Debug)]
pub struct FaceLandmarker {
    detector: Network,
    mesh: Network,
    options: LandmarkOptions,
}

impl FaceLandmarker {
    /// Loads the short-range detector and the face mesh with MediaPipe FaceMesh's options.
    pub fn new() -> Result<FaceLandmarker, LandmarkError> {
        FaceLandmarker::with_options(LandmarkOptions::default())
    }

    /// Loads the networks `options` need.
    pub fn with_options(options: LandmarkOptions) -> Result<FaceLandmarker, LandmarkError> {
        let detector = Network::load(match options.detector {
            DetectorModel::ShortRange => &models::FACE_DETECTION_SHORT_RANGE,
            DetectorModel::FullRange => &models::FACE_DETECTION_FULL_RANGE,
        })?;
        let mesh = Network::load(&models::FACE_LANDMARK)?;
        Ok(FaceLandmarker {
            detector,
            mesh,
            options,
        })
    }

    /// The options it was loaded with.
    pub fn options(&self) -> &LandmarkOptions {
        &self.options
    }

    fn rgb(img: &AnyImage) -> Result<Rgb8, LandmarkError> {
        let (width, height) = img.size();
        if width < MIN_IMAGE_SIDE || height < MIN_IMAGE_SIDE {
            return Err(LandmarkError::TooSmall {
                width,
                height,
                min: MIN_IMAGE_SIDE,
            });
        }
        Ok(Rgb8::from_image(img))
    }

    /// Every face the detector finds, largest box first.
    pub fn detect_faces(&self, img: &AnyImage) -> Result<Vec<Detection>, LandmarkError> {
        self.detect_faces_rgb(&Self::rgb(img)?)
    }

    /// [`detect_faces`](Self::detect_faces) of an 8-bit RGB image.
    pub fn detect_faces_rgb(&self, rgb: &Rgb8) -> Result<Vec<Detection>, LandmarkError> {
        let mut dets = detector::detect(
            &self.detector,
            self.options.detector,
            rgb,
            self.options.min_detection_score,
        )?;
        dets.sort_by(|a, b| b.area().total_cmp(&a.area()));
        Ok(dets)
    }

    /// Every face with its 468 landmarks, largest box first; empty when there is none.
    pub fn detect(&self, img: &AnyImage) -> Result<Vec<Face>, LandmarkError> {
        self.detect_rgb(&Self::rgb(img)?)
    }

    /// [`detect`](Self::detect) of an 8-bit RGB image.
    pub fn detect_rgb(&self, rgb: &Rgb8) -> Result<Vec<Face>, LandmarkError> {
        use rayon::prelude::*;
        // Faces are independent: their meshes run in parallel (rayon), in order.
        let faces: Vec<Option<Face>> = self
            .detect_faces_rgb(rgb)?
            .into_par_iter()
            .map(|det| self.face_of(rgb, det))
            .collect::<Result<_, _>>()?;
        Ok(faces.into_iter().flatten().collect())
    }

    /// The mesh of one detection (one pass, or two with `recrop`); `None` when its presence
    /// score is too low.
    fn face_of(&self, rgb: &Rgb8, det: Detection) -> Result<Option<Face>, LandmarkError> {
        let mut m =
            face_mesh::landmarks_in_roi(&self.mesh, rgb, &face_mesh::roi_from_detection(&det))?;
        if self.options.recrop {
            let roi = face_mesh::roi_from_landmarks(&m.points);
            m = face_mesh::landmarks_in_roi(&self.mesh, rgb, &roi)?;
        }
        if m.presence < self.options.min_presence {
            return Ok(None);
        }
        Ok(Some(Face {
            score: det.score,
            presence: m.presence,
            bbox: det.bbox,
            detection: det,
            points: m.points,
            z: m.z,
            roi: m.roi,
        }))
    }

    /// The largest face, or [`LandmarkError::NoFace`].
    pub fn largest_face(&self, img: &AnyImage) -> Result<Face, LandmarkError> {
        self.detect(img)?
            .into_iter()
            .next()
            .ok_or(LandmarkError::NoFace)
    }
}

/// The landmarker [`detect_faces`] and [`face_landmarks`] share: loaded on first use, with
/// the default options.
pub fn shared() -> Result<&'static FaceLandmarker, LandmarkError> {
    static SHARED: OnceLock<Result<FaceLandmarker, LandmarkError>> = OnceLock::new();
    SHARED
        .get_or_init(FaceLandmarker::new)
        .as_ref()
        .map_err(Clone::clone)
}

/// Every face's detection in `img`, largest first (the shared landmarker).
pub fn detect_faces(img: &AnyImage) -> Result<Vec<Detection>, LandmarkError> {
    shared()?.detect_faces(img)
}

/// Every face with its 468 landmarks in `img`, largest first (the shared landmarker).
pub fn face_landmarks(img: &AnyImage) -> Result<Vec<Face>, LandmarkError> {
    shared()?.detect(img)
}

#[cfg(test)]
mod tests;
