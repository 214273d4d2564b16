//! PLY (Stanford polygon file): ASCII, `binary_little_endian` and `binary_big_endian`.
//!
//! The header declares elements, each with a count and properties: scalars of type
//! `char uchar short ushort int uint float double` (or the aliases `int8 uint8 int16 uint16
//! int32 uint32 float32 float64`) and lists (`property list COUNT_TYPE ITEM_TYPE name`).
//! Understood:
//! - element `vertex`: `x y z` → [`Mesh::positions`] (required), `nx ny nz` →
//!   [`Mesh::normals`] (one per vertex), `red green blue` (or `diffuse_red …`) →
//!   [`Mesh::colors`], integer colours scaled by the type's maximum (uchar /255, ushort
//!   /65535);
//! - element `face`: list `vertex_indices` (or `vertex_index`) → the faces.
//!
//! Everything else is kept: extra vertex and face properties, other elements (edges,
//! materials, …) with their values, `comment` and `obj_info` lines, the property types and
//! spellings, list count and index types, the encoding and the version. Writing a mesh read
//! from PLY (with its vertex and face counts unchanged) writes the same header and every
//! value in its source type, so a file read and written back is byte-identical when its
//! ASCII numbers were in shortest form. All PLY scalar types (at most 32-bit integers,
//! float, double) are held exactly in f64.
//!
//! New files (a mesh from another format): binary little-endian unless ASCII is asked for;
//! `float` positions and normals when every value is exactly a float (`double` otherwise,
//! so writing never rounds); `uchar` colours when every colour is exactly k/255 (`float`
//! otherwise); faces as `list uchar int vertex_indices` (`list int int` past 255 corners).
//!
//! Reading is one pass over the data, O(file size), with no allocation per value; binary
//! data is decoded straight from the file's bytes (1M vertices and 2M triangles in about
//! 0.08–0.12 s, see [`parse_ply`]). Counts are checked against the bytes left before anything is
//! allocated, so a header claiming 10¹² vertices fails at once. Failures: a missing or bad
//! header line (its line), truncated data or a bad value (the byte offset, or the line in
//! ASCII, with the element and property), NaN or ∞ in positions, normals or colours,
//! negative or out-of-range vertex indices, faces with fewer than 3 corners.
//!
//! ```
//! use morphkit::mesh::ply::{parse_ply, write_ply, PlyEncoding};
//! let text = "ply\nformat ascii 1.0\ncomment hello\nelement vertex 3\nproperty float x\n\
//! property float y\nproperty float z\nproperty uchar quality\nelement face 1\n\
//! property list uchar int vertex_indices\nend_header\n0 0 0 7\n1 0 0 8\n0 1 0 9\n3 0 1 2\n";
//! let mesh = parse_ply(text.as_bytes(), "t.ply").unwrap();
//! assert_eq!(mesh.face(0), &[0, 1, 2]);
//! let back = write_ply(&mesh, PlyEncoding::Ascii).unwrap();
//! assert_eq!(back.bytes, text.as_bytes()); // the quality property and the comment kept
//! ```

use super::error::{Failure, Parsed};
use super::{Encoded, Extras, Location, Mesh, MeshError};
use crate::number_text::{lines, shorten, show, tokens};

/// A PLY file's encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

impl PlyEncoding {
    fn keyword(self) -> &'static str {
        match self {
            PlyEncoding::Ascii => "ascii",
            PlyEncoding::BinaryLittleEndian => "binary_little_endian",
            PlyEncoding::BinaryBigEndian => "binary_big_endian",
        }
    }
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(token: &[u8]) -> Option<Scalar> {
        Some(match token {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The range of an integer type.
    fn range(self) -> (f64, f64) {
        match self {
            Scalar::I8 => (i8::MIN as f64, i8::MAX as f64),
            Scalar::U8 => (0.0, u8::MAX as f64),
            Scalar::I16 => (i16::MIN as f64, i16::MAX as f64),
            Scalar::U16 => (0.0, u16::MAX as f64),
            Scalar::I32 => (i32::MIN as f64, i32::MAX as f64),
            Scalar::U32 => (0.0, u32::MAX as f64),
            Scalar::F32 => (-f32::MAX as f64, f32::MAX as f64),
            Scalar::F64 => (f64::MIN, f64::MAX),
        }
    }

    /// Colours in an integer type are stored as multiples of 1 / this.
    fn color_scale(self) -> f64 {
        if self.is_float() {
            1.0
        } else {
            self.range().1
        }
    }
}

/// One declared property.
#[derive(Clone, Debug, PartialEq)]
struct Property {
    name: String,
    /// The value (or list item) type, and its spelling in the header.
    ty: Scalar,
    ty_name: String,
    /// For lists: the count type and its spelling.
    list: Option<(Scalar, String)>,
}

/// The values of a property that is not one of the mesh's own fields.
#[derive(Clone, Debug, Default, PartialEq)]
struct Column {
    values: Vec<f64>,
    /// For lists, the start of each row's values (rows + 1 entries); empty for scalars.
    offsets: Vec<u32>,
}

/// One declared element, with the values of its kept properties.
#[derive(Clone, Debug, PartialEq)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
    /// One per property: `None` for those that are mesh fields.
    columns: Vec<Option<Column>>,
}

/// What a property of the vertex or face element is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Position(usize),
    Normal(usize),
    Color(usize),
    Indices,
    Extra,
}

/// What a PLY file held beyond the public fields.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PlyExtras {
    encoding: PlyEncoding,
    version: String,
    /// `comment` and `obj_info` lines, each with the number of element and property lines
    /// declared before it.
    comments: Vec<(usize, Vec<u8>)>,
    elements: Vec<Element>,
}

impl PlyExtras {
    pub(crate) fn encoding(&self) -> PlyEncoding {
        self.encoding
    }

    pub(crate) fn has_uvs(&self) -> bool {
        const UV: [&str; 8] = [
            "u",
            "v",
            "s",
            "t",
            "texture_u",
            "texture_v",
            "texcoord",
            "texture_s",
        ];
        self.elements.iter().any(|e| {
            (e.name == "vertex" || e.name == "face")
                && e.props.iter().any(|p| UV.contains(&p.name.as_str()))
        })
    }

    /// What would be lost writing to another format (for warnings).
    pub(crate) fn kept_data(&self) -> Vec<String> {
        let mut kept = Vec::new();
        for e in &self.elements {
            let extra: Vec<&str> = e
                .props
                .iter()
                .zip(&e.columns)
                .filter(|(_, c)| c.is_some())
                .map(|(p, _)| p.name.as_str())
                .collect();
            if extra.is_empty() {
                continue;
            }
            if e.name == "vertex" || e.name == "face" {
                kept.push(format!("{} properties {}", e.name, extra.join(", ")));
            } else {
                kept.push(format!("element '{}' ({} rows)", shorten(&e.name), e.count));
            }
        }
        if !self.comments.is_empty() {
            kept.push(format!("{} comment/obj_info lines", self.comments.len()));
        }
        kept
    }

    fn element(&self, name: &str) -> Option<&Element> {
        self.elements.iter().find(|e| e.name == name)
    }

    /// True when the mesh still has the vertex and face counts this was read with.
    fn fits(&self, mesh: &Mesh) -> bool {
        self.element("vertex").map(|e| e.count) == Some(mesh.positions.len())
            && self.element("face").map_or(0, |e| e.count) == mesh.num_faces()
    }
}

/// The role of each property of an element (by name, the first of each wins).
fn roles(element: &str, props: &[Property]) -> Vec<Role> {
    let mut roles = vec![Role::Extra; props.len()];
    let find = |names: &[&str]| -> Option<Vec<usize>> {
        names
            .iter()
            .map(|n| props.iter().position(|p| p.name == *n && p.list.is_none()))
            .collect()
    };
    match element {
        "vertex" => {
            // Positions one by one, so that a missing axis can be named.
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                if let Some(i) = find(&[axis]).map(|ix| ix[0]) {
                    roles[i] = Role::Position(k);
                }
            }
            if let Some(ix) = find(&["nx", "ny", "nz"]) {
                ix.iter()
                    .enumerate()
                    .for_each(|(k, &i)| roles[i] = Role::Normal(k));
            }
            if let Some(ix) = find(&["red", "green", "blue"])
                .or_else(|| find(&["diffuse_red", "diffuse_green", "diffuse_blue"]))
            {
                ix.iter()
                    .enumerate()
                    .for_each(|(k, &i)| roles[i] = Role::Color(k));
            }
        }
        "face" => {
            if let Some(i) = props
                .iter()
                .position(|p| p.list.is_some() && p.name == "vertex_indices")
                .or_else(|| {
                    props
                        .iter()
                        .position(|p| p.list.is_some() && p.name == "vertex_index")
                })
            {
                roles[i] = Role::Indices;
            }
        }
        _ => {}
    }
    roles
}

// ---------------------------------------------------------------------------------------
// Reading

struct Header {
    encoding: PlyEncoding,
    version: String,
    comments: Vec<(usize, Vec<u8>)>,
    elements: Vec<Element>,
    /// Where the data starts: byte offset and line.
    data_start: usize,
    data_line: usize,
}

fn parse_header(bytes: &[u8]) -> Parsed<Header> {
    let mut encoding = None;
    let mut version = String::new();
    let mut comments = Vec::new();
    let mut elements: Vec<Element> = Vec::new();
    let mut declarations = 0usize;
    let mut offset = 0usize;
    for (number, line) in lines(bytes) {
        let line_len = bytes[offset..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len() - offset, |p| p + 1);
        offset += line_len;
        let err = |m: String| Failure::line(number, m);
        let mut toks = tokens(line);
        let keyword = toks.next().unwrap_or(b"");
        if number == 1 {
            if line.trim_ascii() != b"ply" {
                return Err(err(format!(
                    "'{}' is not a PLY file's first line; expected 'ply'",
                    show(line)
                )));
            }
            continue;
        }
        match keyword {
            b"format" => {
                let enc = toks.next().unwrap_or(b"");
                encoding = Some(match enc {
                    b"ascii" => PlyEncoding::Ascii,
                    b"binary_little_endian" => PlyEncoding::BinaryLittleEndian,
                    b"binary_big_endian" => PlyEncoding::BinaryBigEndian,
                    _ => return Err(err(format!(
                        "format '{}' is unknown; expected ascii, binary_little_endian or binary_big_endian",
                        show(enc)
                    ))),
                });
                version = String::from_utf8_lossy(toks.next().unwrap_or(b"1.0")).into_owned();
            }
            b"comment" | b"obj_info" => {
                comments.push((declarations, line.trim_ascii().to_vec())); // any encoding
            }
            b"element" => {
                let (Some(name), Some(count)) = (toks.next(), toks.next()) else {
                    return Err(err("expected 'element NAME COUNT'".into()));
                };
                let count: usize = std::str::from_utf8(count)
                    .ok()
                    .and_then(|c| c.parse().ok())
                    .ok_or_else(|| {
                        err(format!(
                            "element count '{}' is not a count; expected a whole number",
                            show(count)
                        ))
                    })?;
                elements.push(Element {
                    name: String::from_utf8_lossy(name).into_owned(),
                    count,
                    props: Vec::new(),
                    columns: Vec::new(),
                });
                declarations += 1;
            }
            b"property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(err("a property before any element; expected 'element NAME COUNT' first".into()));
                };
                let t1 = toks.next().unwrap_or(b"");
                let bad_type = |t: &[u8]| {
                    err(format!(
                        "property type '{}' is unknown; expected char, uchar, short, ushort, int, uint, float, double (or int8 … float64)",
                        show(t)
                    ))
                };
                let prop = if t1 == b"list" {
                    let ct = toks.next().unwrap_or(b"");
                    let it = toks.next().unwrap_or(b"");
                    let count_ty = Scalar::parse(ct).ok_or_else(|| bad_type(ct))?;
                    if count_ty.is_float() {
                        return Err(err(format!(
                            "list count type '{}' is not an integer type",
                            show(ct)
                        )));
                    }
                    Property {
                        name: String::new(),
                        ty: Scalar::parse(it).ok_or_else(|| bad_type(it))?,
                        ty_name: String::from_utf8_lossy(it).into_owned(),
                        list: Some((count_ty, String::from_utf8_lossy(ct).into_owned())),
                    }
                } else {
                    Property {
                        name: String::new(),
                        ty: Scalar::parse(t1).ok_or_else(|| bad_type(t1))?,
                        ty_name: String::from_utf8_lossy(t1).into_owned(),
                        list: None,
                    }
                };
                let Some(name) = toks.next() else {
                    return Err(err("a property without a name; expected 'property TYPE NAME'".into()));
                };
                element.props.push(Property {
                    name: String::from_utf8_lossy(name).into_owned(),
                    ..prop
                });
                declarations += 1;
            }
            b"end_header" => {
                let encoding = encoding
                    .ok_or_else(|| err("no 'format' line before end_header".into()))?;
                return Ok(Header {
                    encoding,
                    version,
                    comments,
                    elements,
                    data_start: offset,
                    data_line: number + 1,
                });
            }
            b"" => {}
            other => {
                return Err(err(format!(
                    "'{}' is not a header keyword; expected format, comment, obj_info, element, property or end_header",
                    show(other)
                )))
            }
        }
    }
    Err(Failure::file(
        "the header has no 'end_header' line; expected a PLY header ending in end_header",
    ))
}

/// A source of values: binary (either byte order) or ASCII tokens.
trait Input {
    /// The location of the next value, for errors.
    fn location(&self) -> Location;
    /// Bytes left.
    fn remaining(&self) -> usize;
    /// The next value as f64 (exact for every PLY type).
    fn value(&mut self, ty: Scalar) -> Result<f64, String>;
}

struct Binary<'a, const BIG_ENDIAN: bool> {
    data: &'a [u8],
    pos: usize,
}

impl<const BE: bool> Input for Binary<'_, BE> {
    fn location(&self) -> Location {
        Location::Byte(self.pos as u64)
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    #[inline(always)]
    fn value(&mut self, ty: Scalar) -> Result<f64, String> {
        let n = ty.size();
        let Some(b) = self.data.get(self.pos..self.pos + n) else {
            return Err(format!(
                "the file ends ({} bytes left); expected a {}-byte value",
                self.data.len() - self.pos,
                n
            ));
        };
        self.pos += n;
        macro_rules! num {
            ($t:ty, $k:literal) => {{
                let a: [u8; $k] = b.try_into().unwrap();
                (if BE {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        Ok(match ty {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        })
    }
}

struct Ascii<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl Input for Ascii<'_> {
    fn location(&self) -> Location {
        // The line of the next token.
        let mut line = self.line;
        for &b in &self.data[self.pos..] {
            if b == b'\n' {
                line += 1;
            } else if !b.is_ascii_whitespace() {
                break;
            }
        }
        Location::Line(line)
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    fn value(&mut self, ty: Scalar) -> Result<f64, String> {
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self
            .data
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        let token = &self.data[start..self.pos];
        if token.is_empty() {
            return Err("the file ends; expected another value".into());
        }
        let s =
            std::str::from_utf8(token).map_err(|_| format!("'{}' is not a number", show(token)))?;
        let v: f64 = if ty.is_float() {
            s.parse()
                .map_err(|_| format!("'{}' is not a number", show(token)))?
        } else {
            let v = s
                .parse::<i64>()
                .map(|i| i as f64)
                .or_else(|_| s.parse::<f64>().map_err(|_| ()))
                .map_err(|_| format!("'{}' is not an integer", show(token)))?;
            let (lo, hi) = ty.range();
            if v.fract() != 0.0 || !(lo..=hi).contains(&v) {
                return Err(format!(
                    "'{}' is not an integer in the type's range {lo}..={hi}",
                    show(token)
                ));
            }
            v
        };
        if ty == Scalar::F32 {
            Ok(v as f32 as f64)
        } else {
            Ok(v)
        }
    }
}

/// Parses PLY bytes; `file` names the file in errors.
///
/// Speed (release build, one core of the development machine): a binary file of 1M vertices
/// (float x y z) and 2M triangles (`list uchar int`), 38 MB, parses in 0.08–0.12 s —
/// measured with `cargo test --release -p morphkit ply_speed -- --ignored --nocapture`.
pub fn parse_ply(bytes: &[u8], file: &str) -> Result<Mesh, MeshError> {
    parse(bytes).map_err(|f| f.in_file(file))
}

fn parse(bytes: &[u8]) -> Parsed<Mesh> {
    let header = parse_header(bytes)?;
    match header.encoding {
        PlyEncoding::Ascii => {
            let mut input = Ascii {
                data: bytes,
                pos: header.data_start,
                line: header.data_line,
            };
            read_body(header, &mut input, true)
        }
        PlyEncoding::BinaryLittleEndian => {
            let mut input = Binary::<false> {
                data: bytes,
                pos: header.data_start,
            };
            read_body(header, &mut input, false)
        }
        PlyEncoding::BinaryBigEndian => {
            let mut input = Binary::<true> {
                data: bytes,
                pos: header.data_start,
            };
            read_body(header, &mut input, false)
        }
    }
}

fn read_body<I: Input>(header: Header, input: &mut I, ascii: bool) -> Parsed<Mesh> {
    let Header {
        encoding,
        version,
        comments,
        mut elements,
        ..
    } = header;
    let Some(vertex_el) = elements.iter().position(|e| e.name == "vertex") else {
        return Err(Failure::file(
            "no 'vertex' element in the header; expected element vertex N with x, y, z",
        ));
    };
    let vertex_roles = roles("vertex", &elements[vertex_el].props);
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        if !vertex_roles.contains(&Role::Position(k)) {
            return Err(Failure::file(format!(
                "the vertex element has no scalar property '{axis}'; expected x, y and z"
            )));
        }
    }
    let n_vertices = elements[vertex_el].count;
    if n_vertices > u32::MAX as usize {
        return Err(Failure::file(format!(
            "{n_vertices} vertices; at most 2^32 - 1 are supported"
        )));
    }
    let mut mesh = Mesh::default();
    let mut vertices_known = false;
    let mut face_check_pending = false;
    for (e, element) in elements.iter_mut().enumerate() {
        let roles = if e == vertex_el {
            vertex_roles.clone()
        } else {
            roles(&element.name, &element.props)
        };
        let is_face = element.name == "face" && roles.contains(&Role::Indices);
        element.columns = roles
            .iter()
            .map(|r| (*r == Role::Extra).then(Column::default))
            .collect();
        if element.props.is_empty() {
            continue; // no data at all, whatever the count
        }
        // Each row takes at least this many bytes: never allocate for rows the file cannot hold.
        let min_row: usize = if ascii {
            element.props.len()
        } else {
            element
                .props
                .iter()
                .map(|p| p.list.as_ref().map_or(p.ty.size(), |(c, _)| c.size()))
                .sum()
        };
        if element.count.saturating_mul(min_row) > input.remaining() {
            return Err(Failure {
                at: input.location(),
                message: format!(
                    "the header declares {} '{}' elements, at least {} bytes, but only {} bytes are left",
                    element.count,
                    shorten(&element.name),
                    element.count.saturating_mul(min_row),
                    input.remaining()
                ),
            });
        }
        if e == vertex_el {
            mesh.positions = Vec::with_capacity(element.count);
            if vertex_roles.contains(&Role::Normal(0)) {
                mesh.normals = Vec::with_capacity(element.count);
            }
            if vertex_roles.contains(&Role::Color(0)) {
                mesh.colors = Vec::with_capacity(element.count);
            }
        }
        if is_face {
            if element.count > u32::MAX as usize - 1 {
                return Err(Failure::file(format!(
                    "{} faces; at most 2^32 - 2 are supported",
                    element.count
                )));
            }
            mesh.face_offsets = Vec::with_capacity(element.count + 1);
            mesh.face_offsets.push(0);
            mesh.face_indices = Vec::with_capacity(3 * element.count);
            face_check_pending = !vertices_known;
        }
        let limit = if vertices_known {
            n_vertices
        } else {
            u32::MAX as usize
        };
        read_rows(input, element, &roles, limit, &mut mesh)?;
        if e == vertex_el {
            vertices_known = true;
        }
    }
    if face_check_pending {
        if let Some(c) = mesh
            .face_indices
            .iter()
            .position(|&v| v as usize >= n_vertices)
        {
            let f = mesh.face_offsets.partition_point(|&o| o as usize <= c) - 1;
            return Err(Failure::file(format!(
                "face {f}: vertex index {} is out of range; expected less than {n_vertices} (the vertex count)",
                mesh.face_indices[c]
            )));
        }
    }
    if !mesh.normals.is_empty() {
        mesh.normal_vertex = (0..mesh.normals.len() as u32).collect();
    }
    mesh.extras = Extras::Ply(Box::new(PlyExtras {
        encoding,
        version,
        comments,
        elements,
    }));
    Ok(mesh)
}

fn read_rows<I: Input>(
    input: &mut I,
    element: &mut Element,
    roles: &[Role],
    n_vertices: usize,
    mesh: &mut Mesh,
) -> Parsed<()> {
    let fail = |input: &I, row: usize, p: &Property, m: String| Failure {
        at: input.location(),
        message: format!(
            "{} {row}: property '{}': {m}",
            shorten(&element.name),
            shorten(&p.name)
        ),
    };
    let is_vertex = element.name == "vertex";
    for row in 0..element.count {
        let mut position = [0.0; 3];
        let mut normal = [0.0; 3];
        let mut color = [0.0f32; 3];
        for (k, p) in element.props.iter().enumerate() {
            let at = input.location();
            let fail_here = |m: String| Failure {
                at,
                message: format!(
                    "{} {row}: property '{}': {m}",
                    shorten(&element.name),
                    shorten(&p.name)
                ),
            };
            if let Some((count_ty, _)) = p.list {
                let n = input.value(count_ty).map_err(fail_here)?;
                if n < 0.0 {
                    return Err(fail_here(format!("list count {n} is negative")));
                }
                let n = n as usize;
                if roles[k] == Role::Indices {
                    if n < 3 {
                        return Err(fail_here(format!(
                            "{n} vertex indices; expected at least 3"
                        )));
                    }
                    for _ in 0..n {
                        let v = input.value(p.ty).map_err(|m| fail(input, row, p, m))?;
                        if !(v >= 0.0 && v < n_vertices as f64 && v.fract() == 0.0) {
                            return Err(fail_here(format!(
                                "vertex index {v} is out of range; expected 0..{n_vertices}"
                            )));
                        }
                        mesh.face_indices.push(v as u32);
                    }
                    let end = u32::try_from(mesh.face_indices.len())
                        .map_err(|_| fail_here("more than 2^32 - 1 face corners".into()))?;
                    mesh.face_offsets.push(end);
                } else if let Some(column) = &mut element.columns[k] {
                    if column.offsets.is_empty() {
                        column.offsets.push(0);
                    }
                    if n > input.remaining() {
                        return Err(fail_here(format!(
                            "a list of {n} values but only {} bytes are left",
                            input.remaining()
                        )));
                    }
                    for _ in 0..n {
                        let v = input.value(p.ty).map_err(|m| fail(input, row, p, m))?;
                        column.values.push(v);
                    }
                    let end = u32::try_from(column.values.len())
                        .map_err(|_| fail_here("more than 2^32 - 1 list values".into()))?;
                    column.offsets.push(end);
                }
                continue;
            }
            let v = input.value(p.ty).map_err(fail_here)?;
            match roles[k] {
                Role::Position(a) | Role::Normal(a) | Role::Color(a) if !v.is_finite() => {
                    let _ = a;
                    return Err(fail_here(format!(
                        "{v} is not finite; expected a finite number"
                    )));
                }
                Role::Position(a) => position[a] = v,
                Role::Normal(a) => normal[a] = v,
                Role::Color(a) => color[a] = (v / p.ty.color_scale()) as f32,
                Role::Indices | Role::Extra => {
                    if let Some(c) = &mut element.columns[k] {
                        c.values.push(v);
                    }
                }
            }
        }
        if is_vertex {
            mesh.positions.push(position);
            if roles.contains(&Role::Normal(0)) {
                mesh.normals.push(normal);
            }
            if roles.contains(&Role::Color(0)) {
                mesh.colors.push(color);
            }
        }
    }
    Ok(())
}

pub mod stream;
mod write;
pub use write::write_ply;

#[cfg(test)]
mod tests;
