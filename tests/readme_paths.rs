//! The README and the docs/ pages name only files that exist in the repository: every
//! backticked path with a file extension and every relative Markdown link is checked.

use std::path::Path;

const EXTENSIONS: &[&str] = &["rs", "py", "pyi", "md", "h", "c", "toml", "sh", "urdf", "json", "svg", "txt"];

/// Candidate paths in a Markdown text: `` `a/b.rs` `` spans and `](a/b.md)` links.
fn mentioned_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, span) in text.split('`').enumerate() {
        let looks_like_path = !span.is_empty()
            && span.chars().all(|c| c.is_ascii_alphanumeric() || "_./-".contains(c))
            && span.rsplit_once('.').is_some_and(|(stem, ext)| !stem.is_empty() && EXTENSIONS.contains(&ext));
        if i % 2 == 1 && looks_like_path {
            out.push(span.to_owned());
        }
    }
    for link in text.split("](").skip(1) {
        let target = link.split(')').next().unwrap_or("");
        let target = target.split('#').next().unwrap_or("");
        if !target.is_empty() && !target.contains("://") && !target.starts_with('#') {
            out.push(target.to_owned());
        }
    }
    out
}

/// Paths that name build outputs or a user's files, not repository files: anything under
/// `target/`, absolute paths, and bare figure names (`fig13.svg`, written under `--out DIR`).
fn is_generated_or_foreign(p: &str) -> bool {
    p.starts_with("target/") || p.starts_with('/') || p.starts_with('~') || (!p.contains('/') && p.ends_with(".svg"))
}

#[test]
fn readme_and_docs_name_only_existing_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut pages = vec![root.join("README.md")];
    for entry in std::fs::read_dir(root.join("docs")).expect("docs/ exists") {
        let path = entry.expect("readable docs/ entry").path();
        if path.extension().is_some_and(|e| e == "md") {
            pages.push(path);
        }
    }
    let mut missing = Vec::new();
    let mut checked = 0;
    for page in &pages {
        let text = std::fs::read_to_string(page).expect("readable page");
        let dir = page.parent().expect("a page has a folder");
        for p in mentioned_paths(&text) {
            if is_generated_or_foreign(&p) {
                continue;
            }
            checked += 1;
            // A path is relative to the repository root, to the page's folder, or (for the
            // Python pages) to python/.
            let exists = [root.join(&p), dir.join(&p), root.join("python").join(&p)].iter().any(|c| c.exists());
            if !exists {
                missing.push(format!("{}: {p}", page.strip_prefix(root).unwrap_or(page).display()));
            }
        }
    }
    assert!(checked > 20, "the check found only {checked} paths: is the parser broken?");
    assert!(missing.is_empty(), "paths named in the docs that do not exist:\n{}", missing.join("\n"));
}

#[test]
fn the_path_parser_finds_spans_and_links() {
    let text = "see `crates/a/src/lib.rs`, `cargo run`, [theory](docs/theory.md#x) and [web](https://x.io/a.md)";
    assert_eq!(mentioned_paths(text), vec!["crates/a/src/lib.rs".to_owned(), "docs/theory.md".to_owned()]);
}

/// The `docs/theory.md §n` citations of the code, in the files under `dir` (recursively).
fn citations_in(dir: &Path, out: &mut Vec<(String, String)>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() {
            if !matches!(name, "target" | ".git" | "venv" | "__pycache__") {
                citations_in(&path, out);
            }
            continue;
        }
        if !matches!(path.extension().and_then(|e| e.to_str()), Some("rs" | "py" | "pyi" | "h" | "c" | "md" | "sh" | "urdf")) {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&path) else { continue };
        for (i, _) in text.match_indices("docs/theory.md §") {
            let rest = &text[i + "docs/theory.md §".len()..];
            let section: String = rest.chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
            let section = section.trim_end_matches('.').to_owned();
            if !section.is_empty() {
                out.push((path.display().to_string(), section));
            }
        }
    }
}

#[test]
fn every_theory_citation_names_a_section_that_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let theory = std::fs::read_to_string(root.join("docs/theory.md")).expect("docs/theory.md");
    let headings: Vec<&str> = theory.lines().filter(|l| l.starts_with('#')).collect();
    let mut cited = Vec::new();
    for dir in ["crates", "src", "examples", "python", "tests", "benches", "include", "scripts", "docs"] {
        citations_in(&root.join(dir), &mut cited);
    }
    assert!(cited.len() > 50, "found only {} citations: is the scan broken?", cited.len());
    let missing: Vec<String> = cited
        .iter()
        .filter(|(_, s)| !headings.iter().any(|h| h.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '§')).any(|w| w == format!("§{s}"))))
        .map(|(f, s)| format!("{f}: §{s}"))
        .collect();
    assert!(missing.is_empty(), "citations of sections docs/theory.md does not have:\n{}", missing.join("\n"));
}
