//! The demo's gallery: each picture written as it is made, then an index.html of them all.

use crate::output::write_atomic;
use anyhow::Result;
use std::fmt::Write;
use std::path::PathBuf;

/// One picture of the gallery.
pub struct Entry {
    file: String,
    caption: String,
}

/// The pictures written so far.
pub struct Gallery {
    pub dir: PathBuf,
    pub entries: Vec<Entry>,
}

impl Gallery {
    /// Writes `bytes` to `file` in the gallery folder and lists it with its caption.
    pub fn add(&mut self, file: &str, caption: String, bytes: &[u8]) -> Result<()> {
        let path = self.dir.join(file);
        write_atomic(&path, bytes)?;
        say!(
            "wrote {}  ({})",
            path.display(),
            caption.replace('\n', ": ")
        );
        self.entries.push(Entry {
            file: file.to_string(),
            caption,
        });
        Ok(())
    }
}

/// The index page: every picture with its caption.
pub fn index_html(entries: &[Entry]) -> String {
    let mut s = String::from(
        "<!doctype html>\n<meta charset=\"utf-8\">\n<title>morphkit demo</title>\n\
         <style>body{font-family:sans-serif;max-width:1400px;margin:auto}figure{display:inline-block;margin:8px}\
         img{max-width:100%;border:1px solid #ccc}</style>\n<h1>morphkit demo</h1>\n\
         <p>Triangulations coloured by each triangle's smallest angle (red 0°, green 60°). \
         The Delaunay triangulation maximises the smallest angle. Then control-point warps of a \
         grid image.</p>\n",
    );
    for e in entries {
        let caption = e.caption.replace('\n', ": ");
        let _ = writeln!(
            s,
            "<figure><img src=\"{0}\" alt=\"{1}\"><figcaption>{1}</figcaption></figure>",
            e.file, caption
        );
    }
    s
}
