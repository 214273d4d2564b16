//! BlazeFace face detection (Bazarevsky et al. 2019), as MediaPipe's `face_detection` graph
//! runs it.
//!
//! 1. **Letterbox.** The whole image, padded with black to a square of side max(W, H) about
//!    its centre, is cropped to the network's input (128² short range, 192² full range) as
//!    RGB in [−1, 1] (`ImageToTensorCalculator`: `keep_aspect_ratio`, `BORDER_ZERO`).
//! 2. **Anchors** (`SsdAnchorsCalculator`, `fixed_anchor_size`: only centres matter): short
//!    range has strides 8, 16, 16, 16 — a 16² grid with 2 anchors a cell and an 8² grid with
//!    6, 896 in all; full range has stride 4, one anchor a cell on a 48² grid, 2304. Anchor
//!    centres are ((x + ½)/grid, (y + ½)/grid).
//! 3. **Decoding** (`TensorsToDetectionsCalculator`): 16 numbers an anchor, the box centre
//!    offset, width and height and 6 keypoints (eyes, nose tip, mouth, ears — the subject's
//!    right first), all in input pixels, so divided by the input size and added to the anchor
//!    centre; score = sigmoid(clamp(logit, ±100)); anchors below the minimum score (0.5) are
//!    dropped.
//! 4. **Weighted non-maximum suppression** (`NonMaxSuppressionCalculator`, `WEIGHTED`,
//!    overlap: IoU above 0.3): from the best remaining detection, every detection overlapping
//!    it is merged into one whose box and keypoints are the score-weighted means, with the
//!    best one's score.
//! 5. **Projection** from the letterboxed square back to image pixels.
//!
//! Cost: one network run (a few ms) plus O(anchors) decoding and O(kept²) suppression. Failure modes: faces smaller
//! than about a tenth of the longer image side (short range) or a twentieth (full range) are
//! missed; strongly profile or upside-down faces score low; the keypoints are coarse.

use super::crop::{crop_tensor, Border, Roi};
use super::models::Network;
use super::{LandmarkError, Rgb8};
use crate::geom::Point2;

/// One detected face, in image pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    /// The detector's confidence, 0–1.
    pub score: f32,
    /// [left, top, right, bottom].
    pub bbox: [f64; 4],
    /// The subject's right eye, left eye, nose tip, mouth centre, right ear tragion, left ear
    /// tragion (MediaPipe's order; the subject's right is on the image's left).
    pub keypoints: [Point2; 6],
}

impl Detection {
    /// Box area in pixels².
    pub fn area(&self) -> f64 {
        (self.bbox[2] - self.bbox[0]).max(0.0) * (self.bbox[3] - self.bbox[1]).max(0.0)
    }
}

/// Which BlazeFace network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DetectorModel {
    /// Faces within about 2 m of the camera (MediaPipe FaceMesh's detector).
    #[default]
    ShortRange,
    /// Faces within about 5 m: smaller faces, group photos.
    FullRange,
}

/// `SsdAnchorsCalculator` options of a model.
#[derive(Clone, Debug, PartialEq)]
pub struct AnchorOptions {
    pub input_size: usize,
    pub strides: &'static [usize],
    /// 1.0 adds a second anchor per layer (the interpolated scale); 0.0 none.
    pub interpolated_scale_aspect_ratio: f64,
}

impl DetectorModel {
    /// MediaPipe's anchor options (`face_detection_short_range.pbtxt`,
    /// `face_detection_full_range.pbtxt`).
    pub fn anchor_options(self) -> AnchorOptions {
        match self {
            DetectorModel::ShortRange => AnchorOptions {
                input_size: 128,
                strides: &[8, 16, 16, 16],
                interpolated_scale_aspect_ratio: 1.0,
            },
            DetectorModel::FullRange => AnchorOptions {
                input_size: 192,
                strides: &[4],
                interpolated_scale_aspect_ratio: 0.0,
            },
        }
    }
}

/// Anchor centres, normalised to the input square, in the network's output order:
/// layers grouped by equal stride; per group, rows, columns, then the group's anchors
/// (one per layer, two with the interpolated scale) at each cell. With
/// `fixed_anchor_size` every anchor is 1 × 1, so only centres are kept.
pub fn anchors(opt: &AnchorOptions) -> Vec<Point2> {
    let mut out = Vec::new();
    let mut layer = 0;
    while layer < opt.strides.len() {
        let stride = opt.strides[layer];
        let mut per_cell = 0;
        while layer < opt.strides.len() && opt.strides[layer] == stride {
            per_cell += 1 + usize::from(opt.interpolated_scale_aspect_ratio > 0.0);
            layer += 1;
        }
        let grid = opt.input_size.div_ceil(stride);
        for y in 0..grid {
            for x in 0..grid {
                let c = Point2 {
                    x: (x as f64 + 0.5) / grid as f64,
                    y: (y as f64 + 0.5) / grid as f64,
                };
                out.extend(std::iter::repeat_n(c, per_cell));
            }
        }
    }
    out
}

/// A candidate before projection: normalised to the input square.
#[derive(Clone, Debug, PartialEq)]
struct Candidate {
    score: f32,
    /// xmin, ymin, xmax, ymax.
    bbox: [f64; 4],
    keypoints: [Point2; 6],
}

/// Decodes the raw outputs (16 regressors and one logit per anchor) into candidates with
/// a score of at least `min_score`.
fn decode(
    regressors: &[f32],
    logits: &[f32],
    anchors: &[Point2],
    input_size: usize,
    min_score: f32,
) -> Vec<Candidate> {
    let scale = input_size as f64;
    let mut out = Vec::new();
    for (k, a) in anchors.iter().enumerate() {
        let logit = logits[k].clamp(-100.0, 100.0);
        let score = 1.0 / (1.0 + (-logit).exp());
        if score < min_score {
            continue;
        }
        let r = &regressors[16 * k..16 * k + 16];
        let v = |i: usize| f64::from(r[i]) / scale;
        let (cx, cy) = (v(0) + a.x, v(1) + a.y);
        let (w, h) = (v(2), v(3));
        let mut keypoints = [Point2 { x: 0.0, y: 0.0 }; 6];
        for (i, kp) in keypoints.iter_mut().enumerate() {
            *kp = Point2 {
                x: v(4 + 2 * i) + a.x,
                y: v(5 + 2 * i) + a.y,
            };
        }
        out.push(Candidate {
            score,
            bbox: [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0],
            keypoints,
        });
    }
    out
}

/// Intersection over union of two [xmin, ymin, xmax, ymax] boxes; 0 when disjoint.
pub fn iou(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let (l, t) = (a[0].max(b[0]), a[1].max(b[1]));
    let (r, bt) = (a[2].min(b[2]), a[3].min(b[3]));
    if r <= l || bt <= t {
        return 0.0;
    }
    let inter = (r - l) * (bt - t);
    let area = |x: &[f64; 4]| (x[2] - x[0]) * (x[3] - x[1]);
    let union = area(a) + area(b) - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

/// MediaPipe's weighted non-maximum suppression.
fn weighted_nms(mut cands: Vec<Candidate>, threshold: f64) -> Vec<Candidate> {
    cands.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut out = Vec::new();
    while !cands.is_empty() {
        let best = cands[0].bbox;
        let (merge, rest): (Vec<Candidate>, Vec<Candidate>) = cands
            .into_iter()
            .partition(|c| iou(&c.bbox, &best) > threshold);
        cands = rest;
        let Some(first) = merge.first() else { break };
        let mut merged = first.clone();
        let total: f64 = merge.iter().map(|c| f64::from(c.score)).sum();
        if total > 0.0 {
            merged.bbox = [0.0; 4];
            merged.keypoints = [Point2 { x: 0.0, y: 0.0 }; 6];
            for c in &merge {
                let w = f64::from(c.score) / total;
                for i in 0..4 {
                    merged.bbox[i] += w * c.bbox[i];
                }
                for (m, k) in merged.keypoints.iter_mut().zip(&c.keypoints) {
                    m.x += w * k.x;
                    m.y += w * k.y;
                }
            }
        }
        out.push(merged);
    }
    out
}

/// The letterbox: the whole image padded to a square about its centre.
pub fn letterbox(width: usize, height: usize) -> Roi {
    let side = width.max(height) as f64;
    Roi {
        center: Point2 {
            x: width as f64 / 2.0,
            y: height as f64 / 2.0,
        },
        width: side,
        height: side,
        rotation: 0.0,
    }
}

/// Detects faces: every face scoring at least `min_score`, in the suppression's order
/// (best score first).
pub fn detect(
    net: &Network,
    model: DetectorModel,
    img: &Rgb8,
    min_score: f32,
) -> Result<Vec<Detection>, LandmarkError> {
    let opt = model.anchor_options();
    let n = opt.input_size;
    let roi = letterbox(img.width, img.height);
    let input = crop_tensor(img, &roi, n, n, Border::Zero, 1.0 / 127.5, -1.0);
    let outputs = net.run(input)?;
    let anchors = anchors(&opt);
    let (regressors, logits) = match outputs.as_slice() {
        [r, s, ..] if r.len() == 16 * anchors.len() && s.len() == anchors.len() => (r, s),
        _ => {
            return Err(LandmarkError::Model {
                model: net.name.to_string(),
                message: format!(
                    "unexpected output sizes {:?}, expected [{}, {}]",
                    outputs.iter().map(Vec::len).collect::<Vec<_>>(),
                    16 * anchors.len(),
                    anchors.len()
                ),
            })
        }
    };
    let cands = decode(regressors, logits, &anchors, n, min_score);
    let kept = weighted_nms(cands, 0.3);
    let project = |u: f64, v: f64| roi.to_image(u, v);
    Ok(kept
        .into_iter()
        .map(|c| {
            let lt = project(c.bbox[0], c.bbox[1]);
            let rb = project(c.bbox[2], c.bbox[3]);
            Detection {
                score: c.score,
                bbox: [lt.x, lt.y, rb.x, rb.y],
                keypoints: c.keypoints.map(|k| project(k.x, k.y)),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchor_counts_and_centres() {
        let short = anchors(&DetectorModel::ShortRange.anchor_options());
        assert_eq!(short.len(), 896);
        assert_eq!(
            short[0],
            Point2 {
                x: 0.5 / 16.0,
                y: 0.5 / 16.0
            }
        );
        assert_eq!(short[1], short[0]);
        assert_eq!(short[2].x, 1.5 / 16.0);
        assert_eq!(
            short[512],
            Point2 {
                x: 0.5 / 8.0,
                y: 0.5 / 8.0
            }
        );
        assert_eq!(short[512 + 6].x, 1.5 / 8.0);
        let full = anchors(&DetectorModel::FullRange.anchor_options());
        assert_eq!(full.len(), 2304);
        assert_eq!(full[1].x, 1.5 / 48.0);
    }

    #[test]
    fn nms_merges_overlaps_by_score_weight() {
        let kp = [Point2 { x: 0.0, y: 0.0 }; 6];
        let c = |score, x: f64| Candidate {
            score,
            bbox: [x, 0.0, x + 1.0, 1.0],
            keypoints: kp,
        };
        let out = weighted_nms(vec![c(0.6, 0.2), c(0.9, 0.0), c(0.7, 5.0)], 0.3);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].score, 0.9);
        assert!((out[0].bbox[0] - 0.6 * 0.2 / 1.5).abs() < 1e-6);
        assert_eq!(out[1].bbox[0], 5.0);
    }

    #[test]
    fn iou_cases() {
        assert_eq!(iou(&[0.0, 0.0, 1.0, 1.0], &[2.0, 2.0, 3.0, 3.0]), 0.0);
        assert!((iou(&[0.0, 0.0, 2.0, 1.0], &[1.0, 0.0, 3.0, 1.0]) - 1.0 / 3.0).abs() < 1e-12);
    }
}
