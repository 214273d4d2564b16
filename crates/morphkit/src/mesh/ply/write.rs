//! Writing PLY: the source's header and types when the mesh still fits them, else a new
//! file with lossless types (see the [`ply`](super) module docs).

use super::*;
use crate::number_text::{push_f32, push_f64};

/// Where an output property's values come from.
#[derive(Clone, Copy)]
enum Value<'a> {
    Position(usize),
    Normal(usize),
    Color(usize),
    Indices,
    Column(&'a Column),
}

struct OutProperty<'a> {
    name: String,
    ty: Scalar,
    ty_name: String,
    list: Option<(Scalar, String)>,
    value: Value<'a>,
}

struct OutElement<'a> {
    name: String,
    count: usize,
    props: Vec<OutProperty<'a>>,
}

/// True when every value survives a round trip through f32.
fn all_f32(values: impl Iterator<Item = f64>) -> bool {
    values.into_iter().all(|v| v as f32 as f64 == v)
}

fn float_type(exact_in_f32: bool) -> (Scalar, &'static str) {
    if exact_in_f32 {
        (Scalar::F32, "float")
    } else {
        (Scalar::F64, "double")
    }
}

/// Writes a mesh as PLY in `encoding`. A mesh read from PLY with its vertex and face counts
/// unchanged keeps its header, property types and extra data; see the module docs for new
/// files. Warnings say what could not be kept.
pub fn write_ply(mesh: &Mesh, encoding: PlyEncoding) -> Result<Encoded, MeshError> {
    mesh.validate()?;
    let mut warnings = Vec::new();
    let (normals, warning) = mesh.normals_for_format("PLY");
    let has_normals = !mesh.normals.is_empty();
    warnings.extend(warning);
    let source = match &mesh.extras {
        Extras::Ply(e) => Some(e.as_ref()),
        _ => None,
    };
    let fitting = source.filter(|e| e.fits(mesh));
    if let (Some(e), None) = (source, fitting) {
        let kept: Vec<String> = e
            .kept_data()
            .into_iter()
            .filter(|k| !k.contains("comment"))
            .collect();
        if !kept.is_empty() {
            warnings.push(format!(
                "PLY data dropped because the mesh's vertex or face count changed since it was read: {}",
                kept.join(", ")
            ));
        }
    }
    let max_corners = mesh.faces().map(|f| f.len()).max().unwrap_or(0);
    let index_ty = if mesh.positions.len() <= i32::MAX as usize {
        (Scalar::I32, "int")
    } else {
        (Scalar::U32, "uint")
    };
    let count_ty = if max_corners <= 255 {
        (Scalar::U8, "uchar")
    } else {
        (Scalar::I32, "int")
    };
    let color_exact_u8 = mesh
        .colors
        .iter()
        .flatten()
        .all(|&c| ((c as f64 * 255.0).round() / 255.0) as f32 == c);
    let color_ty = if color_exact_u8 {
        (Scalar::U8, "uchar")
    } else {
        (Scalar::F32, "float")
    };
    let new_prop = |name: &str, (ty, ty_name): (Scalar, &str), value| OutProperty {
        name: name.into(),
        ty,
        ty_name: ty_name.into(),
        list: None,
        value,
    };
    let mut elements: Vec<OutElement> = Vec::new();
    match fitting {
        Some(src) => {
            for el in &src.elements {
                let roles = roles(&el.name, &el.props);
                let mut props = Vec::new();
                for ((p, role), column) in el.props.iter().zip(&roles).zip(&el.columns) {
                    let value = match (role, column) {
                        (_, Some(c)) => Value::Column(c),
                        (Role::Position(a), _) => Value::Position(*a),
                        (Role::Normal(a), _) if has_normals => Value::Normal(*a),
                        (Role::Color(a), _) if !mesh.colors.is_empty() => Value::Color(*a),
                        (Role::Indices, _) => Value::Indices,
                        _ => continue, // normals or colours since removed from the mesh
                    };
                    let mut list = p.list.clone();
                    let mut ty = (p.ty, p.ty_name.clone());
                    if let (Value::Indices, Some((c, _))) = (value, &list) {
                        // Widen the types if the faces no longer fit them.
                        if (max_corners as f64) > c.range().1 {
                            list = Some((count_ty.0, count_ty.1.into()));
                        }
                        if (mesh.positions.len() as f64 - 1.0) > p.ty.range().1 {
                            ty = (index_ty.0, index_ty.1.into());
                        }
                    }
                    props.push(OutProperty {
                        name: p.name.clone(),
                        ty: ty.0,
                        ty_name: ty.1,
                        list,
                        value,
                    });
                }
                if el.name == "vertex" {
                    if has_normals && !roles.contains(&Role::Normal(0)) {
                        let t = float_type(all_f32(normals.iter().flatten().copied()));
                        for (k, n) in ["nx", "ny", "nz"].iter().enumerate() {
                            props.push(new_prop(n, t, Value::Normal(k)));
                        }
                    }
                    if !mesh.colors.is_empty() && !roles.contains(&Role::Color(0)) {
                        for (k, n) in ["red", "green", "blue"].iter().enumerate() {
                            props.push(new_prop(n, color_ty, Value::Color(k)));
                        }
                    }
                }
                elements.push(OutElement {
                    name: el.name.clone(),
                    count: el.count,
                    props,
                });
            }
        }
        None => {
            let pt = float_type(all_f32(mesh.positions.iter().flatten().copied()));
            let mut props: Vec<OutProperty> = ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(k, n)| new_prop(n, pt, Value::Position(k)))
                .collect();
            if has_normals {
                let t = float_type(all_f32(normals.iter().flatten().copied()));
                for (k, n) in ["nx", "ny", "nz"].iter().enumerate() {
                    props.push(new_prop(n, t, Value::Normal(k)));
                }
            }
            if !mesh.colors.is_empty() {
                for (k, n) in ["red", "green", "blue"].iter().enumerate() {
                    props.push(new_prop(n, color_ty, Value::Color(k)));
                }
            }
            elements.push(OutElement {
                name: "vertex".into(),
                count: mesh.positions.len(),
                props,
            });
            elements.push(OutElement {
                name: "face".into(),
                count: mesh.num_faces(),
                props: vec![OutProperty {
                    name: "vertex_indices".into(),
                    ty: index_ty.0,
                    ty_name: index_ty.1.into(),
                    list: Some((count_ty.0, count_ty.1.into())),
                    value: Value::Indices,
                }],
            });
        }
    }

    // Header.
    let mut header: Vec<u8> = Vec::new();
    let version = source.map_or("1.0", |s| s.version.as_str());
    header.extend_from_slice(format!("ply\nformat {} {version}\n", encoding.keyword()).as_bytes());
    let comments: &[(usize, Vec<u8>)] = source.map_or(&[], |s| &s.comments);
    let mut comment_iter = comments.iter().peekable();
    let mut declarations = 0usize;
    let mut flush = |header: &mut Vec<u8>, declarations: usize| {
        while let Some((_, c)) = comment_iter.next_if(|(at, _)| *at <= declarations) {
            header.extend_from_slice(c);
            header.push(b'\n');
        }
    };
    flush(&mut header, declarations);
    for el in &elements {
        header.extend_from_slice(format!("element {} {}\n", el.name, el.count).as_bytes());
        declarations += 1;
        flush(&mut header, declarations);
        for p in &el.props {
            match &p.list {
                Some((_, ct)) => header.extend_from_slice(
                    format!("property list {ct} {} {}\n", p.ty_name, p.name).as_bytes(),
                ),
                None => header
                    .extend_from_slice(format!("property {} {}\n", p.ty_name, p.name).as_bytes()),
            }
            declarations += 1;
            flush(&mut header, declarations);
        }
    }
    flush(&mut header, usize::MAX);
    header.extend_from_slice(b"end_header\n");

    let bytes = match encoding {
        PlyEncoding::Ascii => {
            let mut out = AsciiOut {
                text: String::new(),
                first: true,
            };
            write_rows(&mut out, &elements, mesh, &normals);
            header.extend_from_slice(out.text.as_bytes());
            header
        }
        PlyEncoding::BinaryLittleEndian => {
            let mut out = BinaryOut::<false> { bytes: header };
            write_rows(&mut out, &elements, mesh, &normals);
            out.bytes
        }
        PlyEncoding::BinaryBigEndian => {
            let mut out = BinaryOut::<true> { bytes: header };
            write_rows(&mut out, &elements, mesh, &normals);
            out.bytes
        }
    };
    Ok(Encoded { bytes, warnings })
}

trait Output {
    fn put(&mut self, ty: Scalar, v: f64);
    fn end_row(&mut self);
}

struct AsciiOut {
    text: String,
    first: bool,
}

impl Output for AsciiOut {
    fn put(&mut self, ty: Scalar, v: f64) {
        use std::fmt::Write;
        if !self.first {
            self.text.push(' ');
        }
        self.first = false;
        match ty {
            Scalar::F32 => push_f32(&mut self.text, v as f32),
            Scalar::F64 => push_f64(&mut self.text, v),
            _ => {
                let (lo, hi) = ty.range();
                let _ = write!(self.text, "{}", v.round().clamp(lo, hi) as i64);
            }
        }
    }

    fn end_row(&mut self) {
        self.text.push('\n');
        self.first = true;
    }
}

struct BinaryOut<const BIG_ENDIAN: bool> {
    bytes: Vec<u8>,
}

impl<const BE: bool> Output for BinaryOut<BE> {
    #[inline(always)]
    fn put(&mut self, ty: Scalar, v: f64) {
        macro_rules! put {
            ($x:expr) => {{
                let x = $x;
                self.bytes
                    .extend_from_slice(&if BE { x.to_be_bytes() } else { x.to_le_bytes() })
            }};
        }
        match ty {
            Scalar::I8 => put!(v.round() as i8),
            Scalar::U8 => put!(v.round() as u8),
            Scalar::I16 => put!(v.round() as i16),
            Scalar::U16 => put!(v.round() as u16),
            Scalar::I32 => put!(v.round() as i32),
            Scalar::U32 => put!(v.round() as u32),
            Scalar::F32 => put!(v as f32),
            Scalar::F64 => put!(v),
        }
    }

    fn end_row(&mut self) {}
}

// `row` indexes the positions, normals, colours, faces and columns alike.
#[allow(clippy::needless_range_loop)]
fn write_rows<O: Output>(out: &mut O, elements: &[OutElement], mesh: &Mesh, normals: &[[f64; 3]]) {
    for el in elements {
        for row in 0..el.count {
            for p in &el.props {
                match p.value {
                    Value::Position(a) => out.put(p.ty, mesh.positions[row][a]),
                    Value::Normal(a) => out.put(p.ty, normals[row][a]),
                    Value::Color(a) => {
                        out.put(p.ty, mesh.colors[row][a] as f64 * p.ty.color_scale())
                    }
                    Value::Indices => {
                        let face = mesh.face(row);
                        out.put(
                            p.list.as_ref().map_or(Scalar::U8, |l| l.0),
                            face.len() as f64,
                        );
                        for &v in face {
                            out.put(p.ty, v as f64);
                        }
                    }
                    Value::Column(c) if p.list.is_some() => {
                        let (a, b) = match (c.offsets.get(row), c.offsets.get(row + 1)) {
                            (Some(&a), Some(&b)) => (a as usize, b as usize),
                            _ => (0, 0),
                        };
                        out.put(p.list.as_ref().map_or(Scalar::U8, |l| l.0), (b - a) as f64);
                        for &v in &c.values[a..b] {
                            out.put(p.ty, v);
                        }
                    }
                    Value::Column(c) => out.put(p.ty, c.values.get(row).copied().unwrap_or(0.0)),
                }
            }
            out.end_row();
        }
    }
}
