//! Streaming the vertices of a binary PLY file: positions (and normals) changed chunk by
//! chunk, in bounded memory, everything else copied byte for byte — for meshes larger than
//! memory would hold in full (a deformation only moves vertices).
//!
//! The header is read and written back unchanged; the vertex element's records are read a
//! chunk at a time, their `x y z` (and `nx ny nz`) decoded to f64, handed to the caller,
//! and encoded back into the same bytes in their own types (so every other property of the
//! record is untouched); the rest of the file (faces, other elements) is copied as is.
//! Memory: one chunk of records and its f64 copies, O(chunk), whatever the file's size.
//!
//! Streamable files: binary (either byte order), with the vertex element first and of fixed
//! record size (no list properties), and float or double positions and normals.
//! [`PlyVertexStream::open`] says `None` for any other PLY file, which the caller then reads
//! whole.
//!
//! Failures: a bad header (its line), a file shorter than its vertex records (the byte
//! offset), an unreadable input or unwritable output.

use super::{parse_header, roles, PlyEncoding, Role, Scalar};
use crate::mesh::MeshError;
use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::path::Path;

/// Longest header read, bytes.
const MAX_HEADER: usize = 1 << 20;

/// The vertices of one chunk.
pub struct VertexChunk {
    /// Index of the chunk's first vertex in the file.
    pub first: usize,
    pub positions: Vec<[f64; 3]>,
    /// Empty when the file has no normals.
    pub normals: Vec<[f64; 3]>,
}

/// An open binary PLY file whose vertices can be streamed.
pub struct PlyVertexStream {
    file: String,
    reader: BufReader<File>,
    header: Vec<u8>,
    big_endian: bool,
    vertices: usize,
    record: usize,
    /// Byte offset and type of x, y, z and of nx, ny, nz (if present) within a record.
    position: [(usize, Scalar); 3],
    normal: Option<[(usize, Scalar); 3]>,
    data_start: usize,
}

impl PlyVertexStream {
    /// Opens `path`; `Ok(None)` when the file is PLY but not streamable (see the module
    /// docs).
    pub fn open(path: &Path) -> Result<Option<PlyVertexStream>, MeshError> {
        let file = path.display().to_string();
        let read_err = |e: std::io::Error| MeshError::Read {
            file: file.clone(),
            message: e.to_string(),
        };
        let mut reader = BufReader::with_capacity(1 << 20, File::open(path).map_err(read_err)?);
        // The header: bytes up to and including the "end_header" line.
        let mut header = Vec::new();
        let mut byte = [0u8; 1];
        loop {
            if header.len() > MAX_HEADER {
                return Ok(None);
            }
            if reader.read(&mut byte).map_err(read_err)? == 0 {
                break;
            }
            header.push(byte[0]);
            if byte[0] == b'\n' && ends_with_end_header(&header) {
                break;
            }
        }
        let parsed = parse_header(&header).map_err(|f| f.in_file(&file))?;
        let big_endian = match parsed.encoding {
            PlyEncoding::Ascii => return Ok(None),
            PlyEncoding::BinaryLittleEndian => false,
            PlyEncoding::BinaryBigEndian => true,
        };
        let Some(vertex) = parsed.elements.first().filter(|e| e.name == "vertex") else {
            return Ok(None);
        };
        if vertex.props.iter().any(|p| p.list.is_some()) {
            return Ok(None);
        }
        let mut offsets = Vec::with_capacity(vertex.props.len());
        let mut record = 0;
        for p in &vertex.props {
            offsets.push(record);
            record += p.ty.size();
        }
        let (mut position, mut normal) = ([None; 3], [None; 3]);
        for ((role, p), &off) in roles("vertex", &vertex.props)
            .iter()
            .zip(&vertex.props)
            .zip(&offsets)
        {
            match role {
                Role::Position(k) => position[*k] = Some((off, p.ty)),
                Role::Normal(k) => normal[*k] = Some((off, p.ty)),
                _ => {}
            }
        }
        let float = |a: &[Option<(usize, Scalar)>; 3]| -> Option<[(usize, Scalar); 3]> {
            let v = [a[0]?, a[1]?, a[2]?];
            v.iter().all(|(_, t)| t.is_float()).then_some(v)
        };
        let Some(position) = float(&position) else {
            return Ok(None);
        };
        Ok(Some(PlyVertexStream {
            file,
            reader,
            big_endian,
            vertices: vertex.count,
            record,
            position,
            normal: float(&normal),
            data_start: parsed.data_start,
            header,
        }))
    }

    /// The number of vertices the header declares.
    pub fn vertices(&self) -> usize {
        self.vertices
    }

    /// Whether the vertices have normals (`nx ny nz`).
    pub fn has_normals(&self) -> bool {
        self.normal.is_some()
    }

    /// Streams the file into `out`: the header, then each chunk of at most `chunk` vertices
    /// after `f` has changed it, then the rest of the file unchanged.
    pub fn run<W: Write + ?Sized>(
        mut self,
        out: &mut W,
        chunk: usize,
        mut f: impl FnMut(&mut VertexChunk),
    ) -> Result<(), MeshError> {
        let file = self.file.clone();
        let write_err = |e: std::io::Error| MeshError::Write {
            file: "the output".into(),
            message: e.to_string(),
        };
        out.write_all(&self.header).map_err(write_err)?;
        let chunk = chunk.max(1);
        let mut buf = vec![0u8; chunk.min(self.vertices.max(1)) * self.record];
        let mut done = 0;
        while done < self.vertices {
            let n = chunk.min(self.vertices - done);
            let bytes = &mut buf[..n * self.record];
            self.reader.read_exact(bytes).map_err(|_| MeshError::Parse {
                file: file.clone(),
                at: crate::mesh::Location::Byte((self.data_start + done * self.record) as u64),
                message: format!(
                    "vertex {done} …: the file ends inside the {} vertex records the header declares",
                    self.vertices
                ),
            })?;
            let be = self.big_endian;
            let record = self.record;
            let get = |r: &[u8], (off, ty): (usize, Scalar)| decode(&r[off..], ty, be);
            let mut c = VertexChunk {
                first: done,
                positions: bytes
                    .chunks_exact(record)
                    .map(|r| self.position.map(|p| get(r, p)))
                    .collect(),
                normals: match self.normal {
                    Some(nm) => bytes
                        .chunks_exact(record)
                        .map(|r| nm.map(|p| get(r, p)))
                        .collect(),
                    None => Vec::new(),
                },
            };
            f(&mut c);
            // A float property cannot hold a moved position beyond f32: written, it would
            // read back as ±∞.
            for (k, p) in c.positions.iter().enumerate() {
                let too_big = self
                    .position
                    .iter()
                    .zip(p)
                    .find(|((_, ty), &v)| *ty == Scalar::F32 && (v as f32).is_infinite());
                if let Some((_, &v)) = too_big {
                    return Err(MeshError::Invalid(format!(
                        "vertex {}: the moved coordinate {} does not fit the file's float (f32) property (at most ±3.4e38); expected a smaller deformation",
                        done + k,
                        crate::number_text::shown_number(v)
                    )));
                }
            }
            for (k, r) in bytes.chunks_exact_mut(record).enumerate() {
                for (axis, &(off, ty)) in self.position.iter().enumerate() {
                    encode(&mut r[off..], ty, be, c.positions[k][axis]);
                }
                if let Some(nm) = self.normal {
                    for (axis, &(off, ty)) in nm.iter().enumerate() {
                        encode(&mut r[off..], ty, be, c.normals[k][axis]);
                    }
                }
            }
            out.write_all(bytes).map_err(write_err)?;
            done += n;
        }
        std::io::copy(&mut self.reader, out).map_err(|e| MeshError::Read {
            file,
            message: e.to_string(),
        })?;
        out.flush().map_err(write_err)
    }
}

fn ends_with_end_header(header: &[u8]) -> bool {
    let line = header.strip_suffix(b"\n").unwrap_or(header);
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    line.ends_with(b"end_header") && (line.len() == 10 || line[line.len() - 11] == b'\n')
}

/// A float or double at the start of `b`.
fn decode(b: &[u8], ty: Scalar, big_endian: bool) -> f64 {
    match (ty, big_endian) {
        (Scalar::F32, false) => f32::from_le_bytes(b[..4].try_into().unwrap()) as f64,
        (Scalar::F32, true) => f32::from_be_bytes(b[..4].try_into().unwrap()) as f64,
        (Scalar::F64, false) => f64::from_le_bytes(b[..8].try_into().unwrap()),
        (Scalar::F64, true) => f64::from_be_bytes(b[..8].try_into().unwrap()),
        _ => unreachable!("streamed properties are floats (checked in open)"),
    }
}

fn encode(b: &mut [u8], ty: Scalar, big_endian: bool, v: f64) {
    match (ty, big_endian) {
        (Scalar::F32, false) => b[..4].copy_from_slice(&(v as f32).to_le_bytes()),
        (Scalar::F32, true) => b[..4].copy_from_slice(&(v as f32).to_be_bytes()),
        (Scalar::F64, false) => b[..8].copy_from_slice(&v.to_le_bytes()),
        (Scalar::F64, true) => b[..8].copy_from_slice(&v.to_be_bytes()),
        _ => unreachable!("streamed properties are floats (checked in open)"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::ply::{parse_ply, write_ply};
    use crate::mesh::primitives::torus;
    use crate::mesh::vertex_normals::set_vertex_normals;

    #[test]
    fn streaming_equals_reading_whole() {
        let dir = std::env::temp_dir().join(format!("morphkit-ply-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for encoding in [
            PlyEncoding::BinaryLittleEndian,
            PlyEncoding::BinaryBigEndian,
        ] {
            let mut mesh = torus(2.0, 0.5, 24, 12).unwrap();
            set_vertex_normals(&mut mesh);
            let path = dir.join("t.ply");
            std::fs::write(&path, write_ply(&mesh, encoding).unwrap().bytes).unwrap();
            let stream = PlyVertexStream::open(&path).unwrap().expect("streamable");
            assert_eq!(stream.vertices(), mesh.positions.len());
            assert!(stream.has_normals());
            let mut out = Vec::new();
            let mut seen = 0;
            stream
                .run(&mut out, 100, |c| {
                    assert_eq!(c.first, seen);
                    seen += c.positions.len();
                    for p in c.positions.iter_mut() {
                        p[2] += 1.0;
                    }
                })
                .unwrap();
            let back = parse_ply(&out, "out.ply").unwrap();
            assert_eq!(back.face_indices, mesh.face_indices);
            assert_eq!(back.normals, mesh.normals);
            for (a, b) in back.positions.iter().zip(&mesh.positions) {
                assert_eq!([a[0], a[1]], [b[0], b[1]]);
                assert!((a[2] - 1.0 - b[2]).abs() < 1e-6);
            }
        }
        // ASCII files are not streamed.
        let mesh = torus(2.0, 0.5, 8, 6).unwrap();
        let path = dir.join("a.ply");
        std::fs::write(&path, write_ply(&mesh, PlyEncoding::Ascii).unwrap().bytes).unwrap();
        assert!(PlyVertexStream::open(&path).unwrap().is_none());
        // A truncated file is an error naming the byte offset.
        let full = write_ply(&mesh, PlyEncoding::BinaryLittleEndian)
            .unwrap()
            .bytes;
        let path = dir.join("cut.ply");
        std::fs::write(&path, &full[..full.len() / 3]).unwrap();
        let e = PlyVertexStream::open(&path)
            .unwrap()
            .unwrap()
            .run(&mut Vec::new(), 1000, |_| {})
            .unwrap_err();
        assert!(e.to_string().contains("byte"), "{e}");
    }

    #[test]
    fn a_moved_position_beyond_f32_is_refused_not_written_as_infinity() {
        let dir = std::env::temp_dir().join(format!("morphkit-ply-f32-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut mesh = torus(2.0, 0.5, 8, 6).unwrap();
        // Values exact in f32, so that the file stores float properties.
        for p in &mut mesh.positions {
            *p = p.map(|c| c as f32 as f64);
        }
        let bytes = write_ply(&mesh, PlyEncoding::BinaryLittleEndian)
            .unwrap()
            .bytes;
        assert!(String::from_utf8_lossy(&bytes[..200]).contains("property float x"));
        let path = dir.join("f.ply");
        std::fs::write(&path, bytes).unwrap();
        let run = |scale: f64| {
            PlyVertexStream::open(&path)
                .unwrap()
                .unwrap()
                .run(&mut Vec::new(), 10, |c| {
                    c.positions.iter_mut().for_each(|p| p[0] *= scale)
                })
        };
        assert!(run(1e30).is_ok());
        let e = run(1e39).unwrap_err().to_string();
        assert!(
            e.contains("does not fit the file's float (f32) property"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
