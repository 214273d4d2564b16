//! The [safetensors](https://huggingface.co/docs/safetensors) container, which morphkit's own
//! data files (face models, cage bindings) use so that Python users read them with
//! `safetensors.numpy.load_file`, or with nothing but `json` and `numpy`.
//!
//! Layout: an 8-byte little-endian u64 N, then N bytes of JSON header (UTF-8, padded with
//! spaces to a multiple of 8), then the tensor data, little-endian, row-major. The header
//! maps each tensor name to `{"dtype", "shape", "data_offsets": [begin, end]}` (offsets into
//! the data that follows the header; the tensors tile it without gaps or overlaps), and
//! `"__metadata__"` to a map of strings.
//!
//! [`parse`] checks the container — header length, JSON, dtypes, shapes against byte
//! counts, offsets inside the file and tiling the data — and [`Tensor`]'s readers check
//! shapes, dtypes and finiteness; each file format on top checks its own meaning. Errors are
//! plain messages naming the tensor; the caller adds the file name.
//!
//! ```
//! use morphkit::safetensors::{encode, parse, Data};
//! let bytes = encode(&[("w", vec![2, 2], Data::F32(&[1.0, 2.0, 3.0, 4.0]))], &[("kind", "demo")]);
//! let file = parse(&bytes).unwrap();
//! assert_eq!(file.meta("kind"), Some("demo"));
//! assert_eq!(file.get("w").unwrap().f32s(&[Some(2), None]).unwrap(), vec![1.0, 2.0, 3.0, 4.0]);
//! ```

/// A malformed safetensors file or tensor: the message says what was wrong (the caller adds
/// the file name).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SafetensorsError(pub String);

impl From<String> for SafetensorsError {
    fn from(m: String) -> Self {
        SafetensorsError(m)
    }
}

impl From<&str> for SafetensorsError {
    fn from(m: &str) -> Self {
        SafetensorsError(m.to_string())
    }
}

use serde_json::{json, Map, Value};
use std::collections::HashMap;

/// A tensor's values, to be written.
pub enum Data<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
    U32(&'a [u32]),
    I8(&'a [i8]),
}

impl Data<'_> {
    fn dtype_and_bytes(&self) -> (&'static str, usize) {
        match self {
            Data::F32(d) => ("F32", 4 * d.len()),
            Data::F64(d) => ("F64", 8 * d.len()),
            Data::U32(d) => ("U32", 4 * d.len()),
            Data::I8(d) => ("I8", d.len()),
        }
    }

    fn write(&self, out: &mut Vec<u8>) {
        match self {
            Data::F32(d) => d
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            Data::F64(d) => d
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            Data::U32(d) => d
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            Data::I8(d) => out.extend(d.iter().map(|&v| v as u8)),
        }
    }
}

/// A safetensors file of the named tensors (name, shape, values) and string metadata.
pub fn encode(tensors: &[(&str, Vec<usize>, Data)], metadata: &[(&str, &str)]) -> Vec<u8> {
    let mut header = Map::new();
    let meta: Map<String, Value> = metadata
        .iter()
        .map(|(k, v)| ((*k).to_string(), Value::from(*v)))
        .collect();
    header.insert("__metadata__".into(), Value::Object(meta));
    let mut offset = 0usize;
    for (name, shape, data) in tensors {
        let (dtype, bytes) = data.dtype_and_bytes();
        header.insert(
            (*name).into(),
            json!({"dtype": dtype, "shape": shape, "data_offsets": [offset, offset + bytes]}),
        );
        offset += bytes;
    }
    let mut text = Value::Object(header).to_string().into_bytes();
    while !text.len().is_multiple_of(8) {
        text.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + text.len() + offset);
    out.extend_from_slice(&(text.len() as u64).to_le_bytes());
    out.extend_from_slice(&text);
    for (_, _, data) in tensors {
        data.write(&mut out);
    }
    out
}

/// One tensor of a parsed file: its dtype name, shape and raw little-endian bytes.
#[derive(Debug)]
pub struct Tensor<'a> {
    pub name: String,
    pub dtype: String,
    pub shape: Vec<usize>,
    pub bytes: &'a [u8],
}

/// A parsed file: its tensors by name and its metadata.
#[derive(Debug)]
pub struct File<'a> {
    pub tensors: HashMap<String, Tensor<'a>>,
    pub metadata: Map<String, Value>,
}

impl<'a> File<'a> {
    /// A metadata string.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata.get(key).and_then(Value::as_str)
    }

    /// A tensor, or the message that it is missing.
    pub fn get(&self, name: &str) -> Result<&Tensor<'a>, SafetensorsError> {
        self.tensors
            .get(name)
            .ok_or_else(|| format!("tensor {name} is missing").into())
    }
}

/// Parses a safetensors file's bytes, checking the container (not the meaning).
pub fn parse(bytes: &[u8]) -> Result<File<'_>, SafetensorsError> {
    if bytes.len() < 8 {
        return Err(format!(
            "{} bytes: too short for a safetensors file (8-byte header length)",
            bytes.len()
        )
        .into());
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
    if n > (bytes.len() - 8) as u64 {
        return Err(format!(
            "header length {n} is larger than the rest of the file ({} bytes): truncated or not a safetensors file",
            bytes.len() - 8
        ).into());
    }
    let header_end = 8 + n as usize;
    let header: Value = std::str::from_utf8(&bytes[8..header_end])
        .ok()
        .and_then(|t| serde_json::from_str(t).ok())
        .ok_or("the header is not valid UTF-8 JSON")?;
    let Value::Object(header) = header else {
        return Err("the header is not a JSON object".into());
    };
    let data = &bytes[header_end..];
    let mut tensors = HashMap::new();
    let mut ranges = Vec::new();
    let mut metadata = Map::new();
    for (name, v) in &header {
        if name == "__metadata__" {
            metadata = v
                .as_object()
                .cloned()
                .ok_or("__metadata__ is not an object")?;
            continue;
        }
        let terr = |m: &str| format!("tensor {name}: {m}");
        let dtype = v
            .get("dtype")
            .and_then(Value::as_str)
            .ok_or_else(|| terr("no \"dtype\""))?
            .to_string();
        let shape: Vec<usize> = v
            .get("shape")
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(|d| d.as_u64().map(|d| d as usize)).collect())
            .ok_or_else(|| terr("\"shape\" is not a list of non-negative integers"))?;
        let off: Vec<u64> = v
            .get("data_offsets")
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(Value::as_u64).collect())
            .filter(|o: &Vec<u64>| o.len() == 2)
            .ok_or_else(|| terr("\"data_offsets\" is not [begin, end]"))?;
        let (b, e) = (off[0], off[1]);
        if b > e || e > data.len() as u64 {
            return Err(terr(&format!(
                "data_offsets [{b}, {e}] lie outside the {} data bytes (truncated file?)",
                data.len()
            ))
            .into());
        }
        let size = match dtype.as_str() {
            "F32" | "U32" | "I32" => 4,
            "F64" => 8,
            "I8" => 1,
            other => {
                return Err(terr(&format!(
                    "dtype {other} is not supported (F32, F64, U32, I32, I8)"
                ))
                .into())
            }
        };
        let count = shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or_else(|| terr("shape overflows"))?;
        match count.checked_mul(size) {
            None => {
                return Err(terr(&format!(
                    "shape {shape:?} of {dtype} needs more bytes than a 64-bit address holds"
                ))
                .into())
            }
            Some(bytes) if bytes != (e - b) as usize => {
                return Err(terr(&format!(
                    "shape {shape:?} of {dtype} needs {bytes} bytes, but data_offsets [{b}, {e}] span {}",
                    e - b
                ))
                .into())
            }
            Some(_) => {}
        }
        ranges.push((b, e, name.clone()));
        tensors.insert(
            name.clone(),
            Tensor {
                name: name.clone(),
                dtype,
                shape,
                bytes: &data[b as usize..e as usize],
            },
        );
    }
    ranges.sort();
    let mut at = 0;
    for (b, e, name) in &ranges {
        if *b != at {
            return Err(format!(
                "tensor {name}: data starts at {b}, expected {at} (gap or overlap)"
            )
            .into());
        }
        at = *e;
    }
    if at != data.len() as u64 {
        return Err(format!("{} bytes after the last tensor", data.len() as u64 - at).into());
    }
    Ok(File { tensors, metadata })
}

impl Tensor<'_> {
    /// Checks the shape: `None` accepts any extent on that axis.
    pub fn check_shape(&self, want: &[Option<usize>]) -> Result<(), SafetensorsError> {
        let ok = self.shape.len() == want.len()
            && self
                .shape
                .iter()
                .zip(want)
                .all(|(s, w)| w.is_none_or(|w| *s == w));
        if ok {
            return Ok(());
        }
        let want: Vec<String> = want
            .iter()
            .map(|w| w.map_or("*".into(), |w| w.to_string()))
            .collect();
        Err(format!(
            "tensor {}: shape {:?}, expected [{}]",
            self.name,
            self.shape,
            want.join(", ")
        )
        .into())
    }

    /// The values as f64 (from F32 or F64), shape checked, every value finite.
    pub fn f64s(&self, shape: &[Option<usize>]) -> Result<Vec<f64>, SafetensorsError> {
        self.floats(shape, |b| f32::from_le_bytes(b) as f64, f64::from_le_bytes)
    }

    /// The values as f32 (from F32 or F64), shape checked, every value finite as f32.
    pub fn f32s(&self, shape: &[Option<usize>]) -> Result<Vec<f32>, SafetensorsError> {
        self.floats(shape, f32::from_le_bytes, |b| f64::from_le_bytes(b) as f32)
    }

    fn floats<T: Copy + Into<f64>>(
        &self,
        shape: &[Option<usize>],
        from4: impl Fn([u8; 4]) -> T,
        from8: impl Fn([u8; 8]) -> T,
    ) -> Result<Vec<T>, SafetensorsError> {
        self.check_shape(shape)?;
        let v: Vec<T> = match self.dtype.as_str() {
            "F32" => self
                .bytes
                .chunks_exact(4)
                .map(|c| from4(c.try_into().unwrap()))
                .collect(),
            "F64" => self
                .bytes
                .chunks_exact(8)
                .map(|c| from8(c.try_into().unwrap()))
                .collect(),
            d => {
                return Err(format!("tensor {}: dtype {d}, expected F32 or F64", self.name).into())
            }
        };
        if let Some(i) = v.iter().position(|x| !(*x).into().is_finite()) {
            return Err(format!("tensor {}: value {i} is not finite", self.name).into());
        }
        Ok(v)
    }

    /// The values as i8 (from I8), shape checked.
    pub fn i8s(&self, shape: &[Option<usize>]) -> Result<Vec<i8>, SafetensorsError> {
        self.check_shape(shape)?;
        if self.dtype != "I8" {
            return Err(format!("tensor {}: dtype {}, expected I8", self.name, self.dtype).into());
        }
        Ok(self.bytes.iter().map(|&b| b as i8).collect())
    }

    /// The values as u32 (from U32 or non-negative I32), shape checked, each below `below`.
    pub fn u32s(
        &self,
        shape: &[Option<usize>],
        below: usize,
    ) -> Result<Vec<u32>, SafetensorsError> {
        self.check_shape(shape)?;
        let v: Vec<i64> = match self.dtype.as_str() {
            "U32" => self
                .bytes
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes(c.try_into().unwrap()) as i64)
                .collect(),
            "I32" => self
                .bytes
                .chunks_exact(4)
                .map(|c| i32::from_le_bytes(c.try_into().unwrap()) as i64)
                .collect(),
            d => {
                return Err(format!("tensor {}: dtype {d}, expected U32 or I32", self.name).into())
            }
        };
        if let Some(i) = v.iter().position(|&x| x < 0 || x as usize >= below) {
            return Err(format!(
                "tensor {}: entry {i} is {}, expected below {below}",
                self.name, v[i]
            )
            .into());
        }
        Ok(v.into_iter().map(|x| x as u32).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_container_errors() {
        let bytes = encode(
            &[
                ("a", vec![3], Data::F64(&[1.0, 2.5, -3.0])),
                ("t", vec![1, 2], Data::U32(&[4, 7])),
            ],
            &[("format", "x")],
        );
        let f = parse(&bytes).unwrap();
        assert_eq!(
            f.get("a").unwrap().f64s(&[Some(3)]).unwrap(),
            [1.0, 2.5, -3.0]
        );
        assert_eq!(
            f.get("t").unwrap().u32s(&[Some(1), None], 8).unwrap(),
            [4, 7]
        );
        assert!(f
            .get("t")
            .unwrap()
            .u32s(&[None, None], 5)
            .unwrap_err()
            .0
            .contains("entry 1 is 7"));
        assert!(f
            .get("a")
            .unwrap()
            .f64s(&[Some(2)])
            .unwrap_err()
            .0
            .contains("shape [3]"));
        assert!(f.get("b").unwrap_err().0.contains("tensor b is missing"));
        assert!(parse(&bytes[..bytes.len() - 1])
            .unwrap_err()
            .0
            .contains("truncated"));
        assert!(parse(b"abc").unwrap_err().0.contains("too short"));
    }

    #[test]
    fn i8_round_trip_and_dtype_check() {
        let bytes = encode(&[("q", vec![2, 2], Data::I8(&[-127, 0, 5, 127]))], &[]);
        let f = parse(&bytes).unwrap();
        let q = f.get("q").unwrap();
        assert_eq!(q.i8s(&[Some(2), Some(2)]).unwrap(), [-127, 0, 5, 127]);
        assert!(q.f32s(&[None, None]).unwrap_err().0.contains("dtype I8"));
        assert!(q.i8s(&[Some(4)]).unwrap_err().0.contains("shape [2, 2]"));
    }
}
