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
