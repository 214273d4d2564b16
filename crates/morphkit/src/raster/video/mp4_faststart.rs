//! Moves an MP4's `moov` box in front of its media data — "fast start", what
//! `ffmpeg -movflags +faststart` and `qt-faststart` do — so that a player reads the sample
//! tables first and starts playing a file that is still arriving.
//!
//! In place, for a file whose last top-level box is `moov` (as a streaming writer leaves it):
//! the moov is read (it is small: about 12 bytes per frame), its chunk offsets (`stco`,
//! `co64`) are increased by its size, the media data is shifted forward by that size, back
//! to front in 1 MiB blocks, and the moov is written where the media data began. The file
//! keeps its length. Cost: one read and one write of the media data; 1 MiB plus the moov in
//! memory.
//!
//! Failure modes: an I/O error mid-way leaves a broken file (write into a temporary file);
//! a file with the moov already first, or followed by other boxes, or whose 32-bit offsets
//! would overflow, is left as it is (`Ok(false)`) — it is valid as it stands.

use std::io::{self, Read, Seek, SeekFrom, Write};

/// Boxes whose payload is boxes, on the way from `moov` to the chunk offset tables.
const CONTAINERS: [&[u8; 4]; 7] = [
    b"moov", b"trak", b"mdia", b"minf", b"stbl", b"edts", b"dinf",
];

/// Moves the `moov` box of `file` in front of the first `mdat` (see the module docs).
/// Returns whether it moved.
pub fn faststart<F: Read + Write + Seek>(file: &mut F) -> io::Result<bool> {
    faststart_in_blocks(file, 1 << 20)
}

fn faststart_in_blocks<F: Read + Write + Seek>(file: &mut F, block: usize) -> io::Result<bool> {
    let end = file.seek(SeekFrom::End(0))?;
    let boxes = top_level_boxes(file, end)?;
    let (Some(mdat), Some(last)) = (boxes.iter().position(|b| &b.0 == b"mdat"), boxes.last())
    else {
        return Ok(false);
    };
    let (moov_start, moov_len) = (last.1, last.2);
    if &last.0 != b"moov" || boxes.iter().take(mdat).any(|b| &b.0 == b"moov") {
        return Ok(false);
    }
    let media_start = boxes[mdat].1;
    let mut moov = vec![0u8; usize::try_from(moov_len).map_err(io::Error::other)?];
    file.seek(SeekFrom::Start(moov_start))?;
    file.read_exact(&mut moov)?;
    if !shift_chunk_offsets(&mut moov, moov_len) {
        return Ok(false);
    }
    // The media data, back to front, moov_len bytes on.
    let mut block = vec![0u8; block];
    let mut at = moov_start;
    while at > media_start {
        let n = (at - media_start).min(block.len() as u64);
        at -= n;
        let buf = &mut block[..n as usize];
        file.seek(SeekFrom::Start(at))?;
        file.read_exact(buf)?;
        file.seek(SeekFrom::Start(at + moov_len))?;
        file.write_all(buf)?;
    }
    file.seek(SeekFrom::Start(media_start))?;
    file.write_all(&moov)?;
    file.seek(SeekFrom::Start(end))?;
    file.flush()?;
    Ok(true)
}

/// (type, start, length) of each top-level box.
fn top_level_boxes<F: Read + Seek>(file: &mut F, end: u64) -> io::Result<Vec<([u8; 4], u64, u64)>> {
    let bad = |m: &str| io::Error::new(io::ErrorKind::InvalidData, format!("MP4: {m}"));
    let mut boxes = Vec::new();
    let mut at = 0;
    while at < end {
        file.seek(SeekFrom::Start(at))?;
        let mut head = [0u8; 8];
        file.read_exact(&mut head)?;
        let kind: [u8; 4] = head[4..8].try_into().expect("4 bytes");
        let len = match u32::from_be_bytes(head[..4].try_into().expect("4 bytes")) {
            0 => end - at,
            1 => {
                let mut large = [0u8; 8];
                file.read_exact(&mut large)?;
                u64::from_be_bytes(large)
            }
            n => u64::from(n),
        };
        if len < 8 || len > end - at {
            return Err(bad("a box runs past the end of the file"));
        }
        boxes.push((kind, at, len));
        at += len;
    }
    Ok(boxes)
}

/// Adds `by` to every chunk offset in the boxes of `data` (a moov box, or a container's
/// payload); false if a box is malformed or a 32-bit offset would overflow, and then `data`
/// may be half changed.
fn shift_chunk_offsets(data: &mut [u8], by: u64) -> bool {
    let mut at = 0;
    while at + 8 <= data.len() {
        let len = u32::from_be_bytes(data[at..at + 4].try_into().expect("4 bytes")) as usize;
        let kind: [u8; 4] = data[at + 4..at + 8].try_into().expect("4 bytes");
        // Inside the moov every box has a 32-bit size (the writer never makes larger ones).
        if len < 8 || at + len > data.len() {
            return false;
        }
        let payload = &mut data[at + 8..at + len];
        let ok = if CONTAINERS.contains(&&kind) {
            shift_chunk_offsets(payload, by)
        } else if &kind == b"stco" || &kind == b"co64" {
            shift_table(payload, by, if &kind == b"stco" { 4 } else { 8 })
        } else {
            true
        };
        if !ok {
            return false;
        }
        at += len;
    }
    at == data.len()
}

/// An `stco` (`width` 4) or `co64` (8) payload: version and flags, the count, the offsets.
fn shift_table(payload: &mut [u8], by: u64, width: usize) -> bool {
    if payload.len() < 8 {
        return false;
    }
    let count = u32::from_be_bytes(payload[4..8].try_into().expect("4 bytes")) as usize;
    if payload.len() != 8 + count * width {
        return false;
    }
    for entry in payload[8..].chunks_exact_mut(width) {
        if width == 4 {
            let Some(v) = u64::from(u32::from_be_bytes(entry.try_into().expect("4 bytes")))
                .checked_add(by)
                .and_then(|v| u32::try_from(v).ok())
            else {
                return false;
            };
            entry.copy_from_slice(&v.to_be_bytes());
        } else {
            let Some(v) = u64::from_be_bytes(entry.try_into().expect("8 bytes")).checked_add(by)
            else {
                return false;
            };
            entry.copy_from_slice(&v.to_be_bytes());
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn mp4_box(kind: &[u8; 4], payload: &[u8]) -> Vec<u8> {
        let mut b = ((payload.len() + 8) as u32).to_be_bytes().to_vec();
        b.extend_from_slice(kind);
        b.extend_from_slice(payload);
        b
    }

    /// ftyp, an mdat of `media` bytes (byte i is i mod 251), then a moov whose chunk table
    /// (stco, or co64 when `wide`) points at `offsets` in the file.
    fn file(media: usize, offsets: &[u64], wide: bool) -> Vec<u8> {
        let mut out = mp4_box(b"ftyp", b"isom\0\0\x02\0isomavc1");
        let data: Vec<u8> = (0..media).map(|i| (i % 251) as u8).collect();
        out.extend(mp4_box(b"mdat", &data));
        let mut table = vec![0u8; 4];
        table.extend((offsets.len() as u32).to_be_bytes());
        for &o in offsets {
            if wide {
                table.extend(o.to_be_bytes());
            } else {
                table.extend((o as u32).to_be_bytes());
            }
        }
        let stbl = [
            mp4_box(b"stsz", &[0; 12]),
            mp4_box(if wide { b"co64" } else { b"stco" }, &table),
        ]
        .concat();
        let trak = mp4_box(
            b"trak",
            &[
                mp4_box(b"tkhd", &[1; 20]),
                mp4_box(b"mdia", &mp4_box(b"minf", &mp4_box(b"stbl", &stbl))),
            ]
            .concat(),
        );
        out.extend(mp4_box(
            b"moov",
            &[mp4_box(b"mvhd", &[2; 16]), trak].concat(),
        ));
        out
    }

    /// The chunk offsets of a moov-first or moov-last file, as the table says.
    fn offsets_of(bytes: &[u8]) -> Vec<u64> {
        let at = bytes
            .windows(4)
            .position(|w| w == b"stco" || w == b"co64")
            .unwrap();
        let wide = &bytes[at..at + 4] == b"co64";
        let count = u32::from_be_bytes(bytes[at + 8..at + 12].try_into().unwrap()) as usize;
        let width = if wide { 8 } else { 4 };
        (0..count)
            .map(|k| {
                let e = &bytes[at + 12 + k * width..][..width];
                if wide {
                    u64::from_be_bytes(e.try_into().unwrap())
                } else {
                    u64::from(u32::from_be_bytes(e.try_into().unwrap()))
                }
            })
            .collect()
    }

    fn kinds(bytes: &[u8]) -> Vec<String> {
        let mut c = Cursor::new(bytes.to_vec());
        top_level_boxes(&mut c, bytes.len() as u64)
            .unwrap()
            .iter()
            .map(|b| String::from_utf8_lossy(&b.0).into_owned())
            .collect()
    }

    #[test]
    fn moov_moves_first_and_offsets_still_find_their_bytes() {
        for wide in [false, true] {
            // Blocks of 7 bytes: many blocks, the last one short.
            for (media, block) in [(1000, 7), (1000, 1 << 20), (3, 2)] {
                let mdat_payload = 24 + 8; // after the ftyp box and the mdat header
                let offsets: Vec<u64> = (0..media as u64)
                    .step_by(97)
                    .map(|o| mdat_payload + o)
                    .collect();
                let before = file(media, &offsets, wide);
                let mut c = Cursor::new(before.clone());
                assert!(faststart_in_blocks(&mut c, block).unwrap());
                let after = c.into_inner();
                assert_eq!(after.len(), before.len());
                assert_eq!(kinds(&after), ["ftyp", "moov", "mdat"]);
                let moved = offsets_of(&after);
                assert_eq!(moved.len(), offsets.len());
                for (o, m) in offsets.iter().zip(&moved) {
                    assert_eq!(after[*m as usize], before[*o as usize], "{wide} {media}");
                    assert!(m > o);
                }
                // Moving again changes nothing.
                let mut again = Cursor::new(after.clone());
                assert!(!faststart(&mut again).unwrap());
                assert_eq!(again.into_inner(), after);
            }
        }
    }

    #[test]
    fn an_overflowing_offset_or_a_broken_file_is_left_as_it_is() {
        let before = file(100, &[u64::from(u32::MAX) - 10], false);
        let mut c = Cursor::new(before.clone());
        assert!(!faststart(&mut c).unwrap());
        assert_eq!(c.into_inner(), before);
        let mut cut = before.clone();
        cut.truncate(before.len() - 3);
        assert!(faststart(&mut Cursor::new(cut)).is_err());
    }
}
