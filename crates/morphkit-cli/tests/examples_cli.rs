//! The examples tell the truth: every `morphkit …` command in the README's `sh` blocks and in
//! the "Examples:" section of every `morphkit … --help` runs as written and exits 0, and every
//! leaf subcommand's help has examples and describes every argument.
//!
//! The commands run with the built binary in a scratch folder holding a copy of the
//! repository's `examples/` (the inputs, `examples/data/`), so their outputs never land in
//! the repository; the copy must be unchanged afterwards. The README's commands run in one
//! folder in the order they appear (later ones use earlier outputs, as a reader following
//! the README would); each help's commands run in a fresh folder of their own, in order.
//!
//! Synopses (`[--flag …]`, `A|B`, upper-case placeholders) belong in `text` blocks, not in
//! `sh` blocks. A few commands are not run here, each for the reason [`NOT_RUN`] gives.

mod common;

use common::scratch;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_morphkit");

/// The repository root.
fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Example commands that are not run here, by their exact text, and why.
const NOT_RUN: &[(&str, &str)] = &[
    (
        "morphkit demo",
        "the demo takes about 2 minutes in a debug build; cli.rs's demo_writes_the_gallery \
         runs `morphkit demo -o gallery` and checks the gallery",
    ),
    (
        "morphkit demo -o gallery",
        "run and checked by cli.rs's demo_writes_the_gallery",
    ),
];

/// Longest any one example may take (debug build).
const TIMEOUT: Duration = Duration::from_secs(120);

/// One example command: where it was found and its text (continuations joined).
#[derive(Debug)]
struct Example {
    origin: String,
    text: String,
}

/// Splits a command line into words as a POSIX shell would for the simple commands the
/// examples are: blanks separate words, '…' and "…" quote, a backslash escapes the next
/// character, and an unquoted word starting with # starts a comment. Shell syntax beyond
/// that (pipes, redirections, globs, variables, parentheses) is an error: examples are
/// plain commands.
fn split_words(line: &str) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            ' ' | '\t' => {
                if let Some(w) = word.take() {
                    words.push(w);
                }
            }
            '#' if word.is_none() => break,
            '\'' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('\'') => break,
                        Some(q) => w.push(q),
                        None => return Err("unterminated '".into()),
                    }
                }
            }
            '"' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('"') => break,
                        Some('\\') => w.push(chars.next().ok_or("trailing \\")?),
                        Some(q @ ('$' | '`')) => return Err(format!("{q} inside \"…\"")),
                        Some(q) => w.push(q),
                        None => return Err("unterminated \"".into()),
                    }
                }
            }
            '\\' => word
                .get_or_insert_with(String::new)
                .push(chars.next().ok_or("trailing \\")?),
            '|' | '&' | ';' | '<' | '>' | '(' | ')' | '$' | '`' | '*' | '?' | '[' | ']' | '{'
            | '}' | '~' | '…' => {
                return Err(format!(
                    "'{c}' is shell syntax (or a synopsis); an example is a plain command"
                ))
            }
            c => word.get_or_insert_with(String::new).push(c),
        }
    }
    words.extend(word);
    Ok(words)
}

/// Joins lines ending in a backslash with the next one; returns (first line's index, text).
fn joined(lines: &[&str]) -> Vec<(usize, String)> {
    let mut out: Vec<(usize, String)> = Vec::new();
    let mut open = false;
    for (i, line) in lines.iter().enumerate() {
        let (text, continues) = match line.trim_end().strip_suffix('\\') {
            Some(t) => (t, true),
            None => (line.trim_end(), false),
        };
        match out.last_mut() {
            Some(last) if open => {
                last.1.push(' ');
                last.1.push_str(text.trim());
            }
            _ => out.push((i, text.trim().to_string())),
        }
        open = continues;
    }
    out
}

/// The `morphkit …` lines of the README's sh/bash/shell code blocks.
fn readme_examples() -> Vec<Example> {
    let text = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut examples = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let fence = lines[i].trim_start();
        if let Some(lang) = fence.strip_prefix("```") {
            let start = i + 1;
            let mut end = start;
            while end < lines.len() && !lines[end].trim_start().starts_with("```") {
                end += 1;
            }
            if matches!(lang.trim(), "sh" | "bash" | "shell") {
                for (j, line) in joined(&lines[start..end]) {
                    if line.starts_with("morphkit ") || line == "morphkit" {
                        examples.push(Example {
                            origin: format!("README.md:{}", start + j + 1),
                            text: line,
                        });
                    }
                }
            }
            i = end + 1;
        } else {
            i += 1;
        }
    }
    examples
}

/// `morphkit ARGS… --help`.
fn help(path: &[String]) -> String {
    let o = Command::new(BIN).args(path).arg("--help").output().unwrap();
    assert!(
        o.status.success(),
        "morphkit {} --help failed",
        path.join(" ")
    );
    String::from_utf8(o.stdout).unwrap()
}

/// The lines of the help's section `title` (e.g. "Options:"), up to the next unindented line.
fn section<'a>(help: &'a str, title: &str) -> Vec<&'a str> {
    let mut lines = help.lines().skip_while(|l| l.trim_end() != title);
    if lines.next().is_none() {
        return Vec::new();
    }
    lines
        .take_while(|l| l.is_empty() || l.starts_with(' '))
        .collect()
}

/// The subcommands listed in a help's "Commands:" section (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    section(help, "Commands:")
        .iter()
        .filter(|l| l.starts_with("  ") && !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect()
}

/// Every command path below `morphkit` (parents before their subcommands), with its help.
fn command_tree() -> Vec<(Vec<String>, String)> {
    let mut out = Vec::new();
    let mut todo = vec![Vec::<String>::new()];
    while let Some(path) = todo.pop() {
        let h = help(&path);
        let subs = subcommands(&h);
        for s in subs.iter().rev() {
            let mut p = path.clone();
            p.push(s.clone());
            todo.push(p);
        }
        out.push((path, h));
    }
    out
}

/// The commands of a help's "Examples:" section: the indented lines up to the first blank
/// line. Lines starting with `#` are comments; any other line that is not a `morphkit`
/// command is reported as an error.
fn help_examples(help: &str, origin: &str) -> Result<Vec<Example>, String> {
    let Some(at) = help.lines().position(|l| l.trim_end() == "Examples:") else {
        return Ok(Vec::new());
    };
    let lines: Vec<&str> = help
        .lines()
        .skip(at + 1)
        .take_while(|l| !l.trim().is_empty())
        .collect();
    let mut out = Vec::new();
    for (_, text) in joined(&lines) {
        if text.starts_with('#') {
            continue;
        }
        if !text.starts_with("morphkit ") {
            return Err(format!(
                "{origin}: \"{text}\" in Examples is not a morphkit command"
            ));
        }
        out.push(Example {
            origin: origin.to_string(),
            text,
        });
    }
    Ok(out)
}

/// Copies a folder recursively.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}

/// The files below `dir`, relative, sorted.
fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// A scratch folder `work/` with a copy of the repository's `examples/`, and `logs/` beside it.
fn workdir(root: &Path) -> (PathBuf, PathBuf) {
    let (work, logs) = (root.join("work"), root.join("logs"));
    copy_dir(&repo().join("examples"), &work.join("examples"));
    std::fs::create_dir_all(&logs).unwrap();
    (work, logs)
}

/// Asserts that the copy of `examples/` in `work` is still the repository's, file for file.
fn assert_examples_untouched(work: &Path, origin: &str) -> Result<(), String> {
    let (ours, copy) = (repo().join("examples"), work.join("examples"));
    let files = files_below(&ours);
    if files != files_below(&copy) {
        return Err(format!(
            "{origin}: the examples wrote into examples/ (files now: {:?})",
            files_below(&copy)
        ));
    }
    for f in files {
        if std::fs::read(ours.join(&f)).unwrap() != std::fs::read(copy.join(&f)).unwrap() {
            return Err(format!(
                "{origin}: the examples changed examples/{}",
                f.display()
            ));
        }
    }
    Ok(())
}

/// Whether two example lines are the same command: the same text, or the same words (so a
/// trailing comment does not count).
fn same_command(a: &str, b: &str) -> bool {
    a == b || matches!((split_words(a), split_words(b)), (Ok(x), Ok(y)) if x == y)
}

/// Why `text` is not run, if it is one of [`NOT_RUN`].
fn not_run(text: &str) -> Option<&'static str> {
    NOT_RUN
        .iter()
        .find(|(t, _)| same_command(t, text))
        .map(|(_, why)| *why)
}

/// Runs the examples in order in `work`; returns the failures (and prints the times).
fn run_examples(examples: &[Example], work: &Path, logs: &Path) -> Vec<String> {
    let mut failures = Vec::new();
    for (n, ex) in examples.iter().enumerate() {
        if let Some(why) = not_run(&ex.text) {
            println!("not run  {}: {}  ({why})", ex.origin, ex.text);
            continue;
        }
        let words = match split_words(&ex.text) {
            Ok(w) => w,
            Err(e) => {
                failures.push(format!("{}: {}: {e}", ex.origin, ex.text));
                continue;
            }
        };
        let log_path = logs.join(format!("{n:03}.log"));
        let log = File::create(&log_path).unwrap();
        let start = Instant::now();
        let mut child = Command::new(BIN)
            .args(&words[1..])
            .current_dir(work)
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break Some(status);
            }
            if start.elapsed() > TIMEOUT {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let seconds = start.elapsed().as_secs_f64();
        println!("{seconds:6.2} s  {}: {}", ex.origin, ex.text);
        let output = std::fs::read_to_string(&log_path).unwrap_or_default();
        match status {
            Some(s) if s.success() => {}
            Some(s) => failures.push(format!(
                "{}: {}\n  exit {:?} after {seconds:.1} s:\n{}",
                ex.origin,
                ex.text,
                s.code(),
                tail(&output)
            )),
            None => failures.push(format!(
                "{}: {}\n  still running after {} s",
                ex.origin,
                ex.text,
                TIMEOUT.as_secs()
            )),
        }
    }
    failures
}

/// The last lines of a command's output, for a failure message.
fn tail(output: &str) -> String {
    let lines: Vec<&str> = output.lines().collect();
    lines[lines.len().saturating_sub(12)..]
        .iter()
        .map(|l| format!("    {l}\n"))
        .collect()
}

#[test]
fn shell_words_split_like_a_shell() {
    assert_eq!(
        split_words("morphkit a 'b c' \"d\\\"e\" f\\ g  # note").unwrap(),
        ["morphkit", "a", "b c", "d\"e", "f g"]
    );
    assert_eq!(split_words("morphkit x#y").unwrap(), ["morphkit", "x#y"]);
    for synopsis in [
        "morphkit warp IMAGE [--antialias]",
        "morphkit a | head",
        "morphkit a > out",
        "morphkit morph a b -o m.gif   (landmarks found)",
        "morphkit ffd init $X",
    ] {
        assert!(split_words(synopsis).is_err(), "{synopsis}");
    }
    let lines = ["morphkit a \\", "    --b c", "morphkit d"];
    assert_eq!(
        joined(&lines),
        [
            (0, "morphkit a --b c".to_string()),
            (2, "morphkit d".to_string())
        ]
    );
}

#[test]
fn readme_examples_run_as_written() {
    let examples = readme_examples();
    // A guard against the extraction finding nothing.
    assert!(
        examples.len() >= 30,
        "only {} README examples",
        examples.len()
    );
    let root = scratch("examples-readme");
    let (work, logs) = workdir(&root);
    let mut failures = run_examples(&examples, &work, &logs);
    failures.extend(assert_examples_untouched(&work, "README.md").err());
    assert!(
        failures.is_empty(),
        "{} of {} README examples failed:\n{}",
        failures.len(),
        examples.len(),
        failures.join("\n")
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn help_examples_run_as_written() {
    let root = scratch("examples-help");
    let mut failures = Vec::new();
    let mut count = 0;
    for (n, (path, h)) in command_tree().iter().enumerate() {
        let origin = format!(
            "`{}`",
            [
                &["morphkit".to_string()],
                &path[..],
                &["--help".to_string()]
            ]
            .concat()
            .join(" ")
        );
        let examples = match help_examples(h, &origin) {
            Ok(e) => e,
            Err(e) => {
                failures.push(e);
                continue;
            }
        };
        if examples.is_empty() {
            continue;
        }
        count += examples.len();
        let (work, logs) = workdir(&root.join(format!("{n:02}")));
        failures.extend(run_examples(&examples, &work, &logs));
        failures.extend(assert_examples_untouched(&work, &origin).err());
    }
    assert!(count >= 40, "only {count} help examples");
    assert!(
        failures.is_empty(),
        "{} help examples failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn not_run_lists_only_examples_that_exist() {
    let mut all: Vec<String> = readme_examples().into_iter().map(|e| e.text).collect();
    for (path, h) in command_tree() {
        if let Ok(e) = help_examples(&h, &path.join(" ")) {
            all.extend(e.into_iter().map(|e| e.text));
        }
    }
    for (text, _) in NOT_RUN {
        assert!(
            all.iter().any(|a| same_command(a, text)),
            "NOT_RUN lists \"{text}\", which no README or help example is any more: remove it"
        );
    }
}

/// The entries of an "Arguments:" or "Options:" section, each with its description (the
/// text after the argument itself, without clap's `[default: …]`-style notes and the list of
/// possible values).
fn entries(lines: &[&str]) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    let mut in_values = false;
    for line in lines {
        let indent = line.len() - line.trim_start().len();
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if indent < 10 && (t.starts_with('-') || t.starts_with('<') || t.starts_with('[')) {
            in_values = false;
            // The argument's own text ends at the first run of two spaces.
            let (spec, rest) = match t.find("  ") {
                Some(k) => (&t[..k], t[k..].trim()),
                None => (t, ""),
            };
            out.push((spec.to_string(), rest.to_string()));
        } else if let Some(last) = out.last_mut() {
            if t == "Possible values:" {
                in_values = true;
            } else if !in_values {
                last.1.push(' ');
                last.1.push_str(t);
            }
        }
    }
    for (_, desc) in out.iter_mut() {
        for note in ["[default:", "[possible values:", "[aliases:", "[env:"] {
            while let Some(k) = desc.find(note) {
                let end = desc[k..].find(']').map_or(desc.len(), |e| k + e + 1);
                desc.replace_range(k..end, "");
            }
        }
        *desc = desc.trim().to_string();
    }
    out
}

#[test]
fn every_leaf_help_has_examples_and_describes_every_argument() {
    let mut problems = Vec::new();
    let mut leaves = 0;
    for (path, h) in command_tree() {
        let name = format!("morphkit {}", path.join(" "));
        if !subcommands(&h).is_empty() || path.is_empty() {
            continue;
        }
        leaves += 1;
        match help_examples(&h, &name) {
            Ok(e) if e.is_empty() => problems.push(format!("{name}: no Examples section")),
            Ok(_) => {}
            Err(e) => problems.push(e),
        }
        let mut args = entries(&section(&h, "Arguments:"));
        args.extend(entries(&section(&h, "Options:")));
        assert!(!args.is_empty(), "{name}: no arguments parsed from\n{h}");
        for (spec, desc) in args {
            if desc.is_empty() {
                problems.push(format!("{name}: {spec} has no description"));
            }
        }
    }
    assert!(leaves >= 25, "only {leaves} leaf subcommands found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
