//! The library's layering, checked on its source: every module uses only modules on floors
//! below its own (README, "Architecture"). A `crate::X` path (in code, `use` lists or doc
//! links) from a file of module M to another top-level module X must have
//! floor(X) < floor(M); within floor 1, `geom` is the ground the other three stand on.

use std::collections::BTreeMap;
use std::path::Path;

/// The floor of each top-level module of `crates/morphkit/src`.
const FLOORS: &[(&str, u32)] = &[
    ("geom", 0),
    ("atomic_write", 1),
    ("buffer", 1),
    ("number_text", 1),
    ("progress", 1),
    ("random", 1),
    ("safetensors", 1),
    ("points", 2),
    ("triangulation", 2),
    ("mesh", 2),
    ("raster", 2),
    ("warp", 3),
    ("ffd", 3),
    ("cage", 3),
    ("render", 3),
    ("landmarks", 3),
    ("face", 4),
    ("morph", 4),
    ("batch", 4),
];

fn floor(module: &str) -> Option<u32> {
    FLOORS.iter().find(|(m, _)| *m == module).map(|&(_, f)| f)
}

/// Every top-level module named after `crate::` in `text`, including those inside
/// `crate::{a, b::c}` lists.
fn referenced(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    for (i, _) in text.match_indices("crate::") {
        if i > 0 {
            let prev = text.as_bytes()[i - 1];
            if prev.is_ascii_alphanumeric() || prev == b'_' {
                continue; // e.g. `morphkit_crate::`
            }
        }
        let rest = &text[i + "crate::".len()..];
        if let Some(list) = rest.strip_prefix('{') {
            // Top-level items of the list: split at depth-0 commas.
            let mut depth = 0;
            let mut start = 0;
            for (k, c) in list.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        out.push(ident(list[start..k].trim()));
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(ident(list[start..k].trim()));
                        start = k + 1;
                    }
                    _ => {}
                }
            }
        } else {
            out.push(ident(rest));
        }
    }
    out
}

fn visit(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            visit(&path, files);
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
}

#[test]
fn every_module_uses_only_lower_floors() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    visit(&src, &mut files);
    let mut wrong: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut seen = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "error" {
            continue; // the root: re-exports, and the error type gathering every floor's errors
        }
        let own = floor(&module).unwrap_or_else(|| panic!("{module}: give it a floor in FLOORS"));
        let text = std::fs::read_to_string(file).unwrap();
        for target in referenced(&text) {
            seen += 1;
            if target == module || target.is_empty() {
                continue;
            }
            // `crate::Error` and `crate::Point2` are the root's re-exports.
            let Some(f) = floor(&target) else { continue };
            if f >= own {
                wrong
                    .entry(rel.display().to_string())
                    .or_default()
                    .push(format!("{target} (floor {f}, own floor {own})"));
            }
        }
    }
    assert!(seen > 100, "the scan found only {seen} crate:: paths");
    assert!(
        wrong.is_empty(),
        "sideways or upward references: {wrong:#?}"
    );
}

#[test]
fn the_scanner_reads_use_lists() {
    let got = referenced("use crate::{geom::{a, b}, raster::Image};\nx = crate::warp::W;");
    assert_eq!(got, ["geom", "raster", "warp"]);
}
