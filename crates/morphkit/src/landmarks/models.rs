//! The embedded networks: their bytes, checksums and loading into tract plans.
//!
//! The three ONNX files in `crates/morphkit/data/landmarks/` (converted from MediaPipe 0.10.14's
//! TFLite models by `scripts/convert_landmark_models.sh`; Apache-2.0, Google LLC, see the
//! `NOTICE` there) are compiled into the library with `include_bytes!`: nothing is read or
//! downloaded at run time. Each is checked against its SHA-256 before tract parses it, so a
//! file changed after its checksum was recorded is a typed error, [`LandmarkError::Checksum`],
//! not a network giving wrong points.
//!
//! Loading (parse, type, optimise) takes a fraction of a second (0.8 s for two networks in
//! a debug build of the CLI); do it once
//! (a [`FaceLandmarker`](super::FaceLandmarker)) and reuse the plan.

use super::LandmarkError;
use sha2::{Digest, Sha256};
use std::sync::Arc;
use tract_onnx::prelude::*;

/// An embedded network: name, bytes, SHA-256 (hex) and input size (square, NHWC RGB).
#[derive(Clone, Copy, Debug)]
pub struct EmbeddedModel {
    pub name: &'static str,
    pub bytes: &'static [u8],
    pub sha256: &'static str,
    pub input_size: usize,
}

/// BlazeFace short range (faces within about 2 m; 128 × 128 input, 896 anchors).
pub const FACE_DETECTION_SHORT_RANGE: EmbeddedModel = EmbeddedModel {
    name: "face_detection_short_range.onnx",
    bytes: include_bytes!("../../data/landmarks/face_detection_short_range.onnx"),
    sha256: "dcd5402a22be8889e7f001dcf52821c7df986cfbc818b6b459213e6d4d7419ca",
    input_size: 128,
};

/// BlazeFace full range (faces within about 5 m; 192 × 192 input, 2304 anchors).
pub const FACE_DETECTION_FULL_RANGE: EmbeddedModel = EmbeddedModel {
    name: "face_detection_full_range_sparse.onnx",
    bytes: include_bytes!("../../data/landmarks/face_detection_full_range_sparse.onnx"),
    sha256: "80ee2e253f3385bae45516168ac6351cf383e24db738ae37baad876d626413e8",
    input_size: 192,
};

/// The face mesh (468 landmarks; 192 × 192 input).
pub const FACE_LANDMARK: EmbeddedModel = EmbeddedModel {
    name: "face_landmark.onnx",
    bytes: include_bytes!("../../data/landmarks/face_landmark.onnx"),
    sha256: "950d5114101daab4551e559d566da86706cd5302de9d73d5ed28c9d73c48b2e5",
    input_size: 192,
};

/// The SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Checks `bytes` against the expected SHA-256 (hex) of the model `name`.
pub fn verify_checksum(name: &str, bytes: &[u8], expected: &str) -> Result<(), LandmarkError> {
    let actual = sha256_hex(bytes);
    if actual.eq_ignore_ascii_case(expected) {
        Ok(())
    } else {
        Err(LandmarkError::Checksum {
            model: name.to_string(),
            expected: expected.to_string(),
            actual,
        })
    }
}

/// A loaded network, ready to run (the plan is shared, read-only; safe across threads).
#[derive(Clone, Debug)]
pub struct Network {
    pub name: &'static str,
    pub input_size: usize,
    plan: Arc<TypedSimplePlan>,
}

impl Network {
    /// Verifies and loads an embedded model.
    pub fn load(model: &EmbeddedModel) -> Result<Network, LandmarkError> {
        verify_checksum(model.name, model.bytes, model.sha256)?;
        let n = model.input_size;
        let fail = |e: TractError| LandmarkError::Model {
            model: model.name.to_string(),
            message: format!("{e:#}"),
        };
        let mut onnx = tract_onnx::onnx();
        onnx.op_register.insert("PRelu", prelu_by_min_max);
        let plan = onnx
            .model_for_read(&mut std::io::Cursor::new(model.bytes))
            .and_then(|m| m.with_input_fact(0, f32::fact([1, n, n, 3]).into()))
            .and_then(|m| m.into_optimized())
            .and_then(|m| m.into_runnable())
            .map_err(fail)?;
        Ok(Network {
            name: model.name,
            input_size: n,
            plan,
        })
    }

    /// Runs the network on one `input_size`² RGB tensor (NHWC, f32) and returns each output
    /// flattened, in the model's output order.
    pub fn run(&self, input: Vec<f32>) -> Result<Vec<Vec<f32>>, LandmarkError> {
        let n = self.input_size;
        let fail = |e: TractError| LandmarkError::Model {
            model: self.name.to_string(),
            message: format!("{e:#}"),
        };
        let tensor = Tensor::from_shape(&[1, n, n, 3], &input).map_err(fail)?;
        let outputs = self.plan.run(tvec!(tensor.into())).map_err(fail)?;
        outputs
            .iter()
            .map(|t| {
                t.try_as_plain_ram()
                    .and_then(|v| v.as_slice::<f32>().map(<[f32]>::to_vec))
            })
            .collect::<TractResult<Vec<_>>>()
            .map_err(fail)
    }
}

impl Network {
    /// Time per kind of operation (tract's op names, e.g. `Conv`, `Add`), milliseconds per
    /// run, summed over the network's nodes and averaged over `runs` runs on zeros; largest
    /// first. For benchmarks: where inference time goes.
    pub fn profile_ops(&self, runs: usize) -> Result<Vec<(String, f64)>, LandmarkError> {
        use std::collections::HashMap;
        use std::time::Instant;
        let n = self.input_size;
        let fail = |e: TractError| LandmarkError::Model {
            model: self.name.to_string(),
            message: format!("{e:#}"),
        };
        let mut state = self.plan.spawn().map_err(fail)?;
        let mut times: HashMap<String, f64> = HashMap::new();
        for _ in 0..runs.max(1) {
            let input = Tensor::from_shape(&[1, n, n, 3], &vec![0f32; n * n * 3]).map_err(fail)?;
            state
                .run_plan_with_eval(tvec!(input.into()), |ctx, op_state, node, inputs| {
                    let t = Instant::now();
                    let r = tract_onnx::tract_core::plan::eval(ctx, op_state, node, inputs);
                    *times.entry(node.op().name().to_string()).or_default() +=
                        t.elapsed().as_secs_f64() * 1e3;
                    r
                })
                .map_err(fail)?;
        }
        let mut out: Vec<(String, f64)> = times
            .into_iter()
            .map(|(k, v)| (k, v / runs.max(1) as f64))
            .collect();
        out.sort_by(|a, b| b.1.total_cmp(&a.1));
        Ok(out)
    }
}

/// ONNX `PRelu` (x for x > 0, slope · x otherwise; a slope per channel) as
/// max(x, 0) + slope · min(x, 0): the same values, by four element-wise operations that tract
/// runs with its vector kernels (by scalar, and broadcast along the channels), where its own
/// expansion compares, selects and multiplies through generic loops — 37 % of the face mesh
/// network's time.
fn prelu_by_min_max(
    _: &tract_onnx::model::ParsingContext,
    _: &tract_onnx::pb::NodeProto,
) -> TractResult<(
    Box<dyn tract_onnx::tract_hir::internal::InferenceOp>,
    Vec<String>,
)> {
    Ok((
        tract_onnx::tract_hir::internal::expand(PreluByMinMax),
        vec![],
    ))
}

#[derive(Clone, Debug, Hash, PartialEq, Eq)]
struct PreluByMinMax;

impl tract_onnx::tract_hir::internal::Expansion for PreluByMinMax {
    fn name(&self) -> tract_onnx::tract_hir::internal::StaticName {
        "PreluByMinMax".into()
    }

    fn rules<'r, 'p: 'r, 's: 'r>(
        &'s self,
        s: &mut tract_onnx::tract_hir::internal::Solver<'r>,
        inputs: &'p [tract_onnx::tract_hir::internal::TensorProxy],
        outputs: &'p [tract_onnx::tract_hir::internal::TensorProxy],
    ) -> tract_onnx::tract_hir::internal::InferenceResult {
        tract_onnx::tract_hir::internal::check_input_arity(inputs, 2)?;
        tract_onnx::tract_hir::internal::check_output_arity(outputs, 1)?;
        s.equals(&inputs[0].datum_type, &outputs[0].datum_type)?;
        s.equals(&inputs[0].shape, &outputs[0].shape)?;
        Ok(())
    }

    fn wire(
        &self,
        name: &str,
        model: &mut TypedModel,
        inputs: &[OutletId],
    ) -> TractResult<TVec<OutletId>> {
        use tract_onnx::tract_core::ops::math;
        let x = inputs[0];
        let mut slope = inputs[1];
        let rank = model.outlet_fact(x)?.rank();
        while model.outlet_fact(slope)?.rank() < rank {
            let r = model.outlet_fact(slope)?.rank();
            slope = model.wire_node(
                format!("{name}.add-axis-{r}"),
                tract_onnx::tract_core::ops::change_axes::AxisOp::Add(0),
                &[slope],
            )?[0];
        }
        let zero = tensor0(0.0f32)
            .cast_to_dt(model.outlet_fact(x)?.datum_type)?
            .into_owned()
            .broadcast_into_rank(rank)?;
        let zero = model.add_const(format!("{name}.zero"), zero)?;
        let pos = model.wire_node(format!("{name}.max"), math::max(), &[x, zero])?[0];
        let neg = model.wire_node(format!("{name}.min"), math::min(), &[x, zero])?[0];
        let scaled = model.wire_node(format!("{name}.mul"), math::mul(), &[neg, slope])?[0];
        model.wire_node(format!("{name}.add"), math::add(), &[pos, scaled])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_checksums_match() {
        for m in [
            FACE_DETECTION_SHORT_RANGE,
            FACE_DETECTION_FULL_RANGE,
            FACE_LANDMARK,
        ] {
            verify_checksum(m.name, m.bytes, m.sha256).unwrap();
        }
    }

    #[test]
    fn altered_model_is_a_checksum_error() {
        let mut bytes = FACE_LANDMARK.bytes.to_vec();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 1;
        let e = verify_checksum(FACE_LANDMARK.name, &bytes, FACE_LANDMARK.sha256).unwrap_err();
        assert!(matches!(e, LandmarkError::Checksum { .. }), "{e}");
        assert!(e.to_string().contains("face_landmark.onnx"), "{e}");
    }

    #[test]
    fn sha256_known_value() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
