//! A bounded fuzz test of URDF and JSON model loading (issue 13 item 4), part of the normal
//! `cargo test`: valid texts are mutated with a seeded RNG (byte flips, token deletion and
//! duplication, numeric extremes, deep nesting, huge counts, entities and DTDs) and loaded.
//! Every load must return (no panic), every error must have a message, and every accepted model
//! must be physically valid and survive a URDF and a JSON round trip.
//!
//! Run it longer, or replay one case:
//!
//! ```text
//! SPACEARM_FUZZ_SECS=600 cargo test --release -p spacearm-model --test fuzz_load -- --nocapture
//! SPACEARM_FUZZ_SEED=12345 SPACEARM_FUZZ_SECS=0 cargo test -p spacearm-model --test fuzz_load
//! ```
//!
//! `SPACEARM_FUZZ_SECS` (default 10) is the time budget of each of the two tests;
//! `SPACEARM_FUZZ_SEED` (default 1) is the first case's seed, case `k` uses seed + k, and a
//! failure names its seed. With `SPACEARM_FUZZ_SECS=0` only the first case runs.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use nalgebra::{Matrix3, SymmetricEigen};
use spacearm_model::{Base, Inertia, Model, ModelError};
use spacearm_testutil::{Rng, random_tree};

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(default)
}

fn budget() -> Duration {
    Duration::from_secs(env_u64("SPACEARM_FUZZ_SECS", 10))
}

const EXTREMES: [&str; 22] = [
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "NaN",
    "nan",
    "-inf",
    "inf",
    "infinity",
    "-0",
    "1e999999",
    "-1e999999",
    "4.9e-324",
    "1e-320",
    "0x10",
    "1,5",
    "",
    " ",
    "-1",
    "1e",
    "+.5",
    "00000000000000000000001",
    "9007199254740993",
];
const SNIPPETS: [&str; 16] = [
    "&amp;",
    "&lt;",
    "&#0;",
    "&#x110000;",
    "&#65;",
    "&unknown;",
    "&",
    "<![CDATA[x]]>",
    "<!-- c -->",
    "<?pi x?>",
    "\"",
    "'",
    "<mimic joint=\"j\"/>",
    "<limit/>",
    "<origin xyz=\"1e308 1e308 1e308\"/>",
    "<inertial><mass value=\"1e308\"/><inertia ixx=\"1e308\" ixy=\"0\" ixz=\"0\" iyy=\"1e308\" iyz=\"0\" izz=\"-1e308\"/></inertial>",
];
const DTDS: [&str; 3] = [
    "<!DOCTYPE robot [<!ENTITY x SYSTEM \"file:///etc/passwd\">]>",
    "<!DOCTYPE robot [<!ENTITY a \"aaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;\"><!ENTITY c \"&b;&b;&b;&b;&b;&b;&b;&b;\">]>",
    "<!DOCTYPE robot SYSTEM \"http://example.invalid/robot.dtd\">",
];

/// Byte offsets of numbers (a digit run with sign, point, exponent) in `s`.
fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && (b[start - 1] == b'-' || b[start - 1] == b'.') {
                start -= 1;
            }
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+')) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Byte offsets where a token starts (after whitespace, at '<', '>', '"', ',').
fn token_starts(s: &str) -> Vec<usize> {
    let b = s.as_bytes();
    (0..b.len()).filter(|&i| i == 0 || matches!(b[i], b'<' | b'>' | b'"' | b',' | b'{' | b'[') || b[i - 1].is_ascii_whitespace()).collect()
}

fn pick<'a>(rng: &mut Rng, v: &[&'a str]) -> &'a str {
    v[rng.below(v.len())]
}

/// One mutation of `s`; works on bytes, and returns `None` if the result is not UTF-8.
fn mutate(rng: &mut Rng, s: &str, json: bool) -> String {
    let mut s = s.to_owned();
    for _ in 0..1 + rng.below(4) {
        let b = s.as_bytes().to_vec();
        if b.is_empty() {
            break;
        }
        let at = rng.below(b.len() + 1);
        let new: Vec<u8> = match rng.below(9) {
            // Byte flip: a troublesome character or any byte.
            0 => {
                let mut v = b.clone();
                let i = rng.below(v.len());
                const BYTES: &[u8] = b"<>\"'/&=;:,.-+e0 \t\n{}[]";
                v[i] = if rng.chance(0.5) { BYTES[rng.below(BYTES.len())] } else { rng.next_u64() as u8 };
                v
            }
            // Delete a token span.
            1 => {
                let t = token_starts(&s);
                let i = t[rng.below(t.len())];
                let len = 1 + rng.below(40);
                let end = (i + len).min(b.len());
                [&b[..i], &b[end..]].concat()
            }
            // Duplicate a span (an attribute, an element, a list entry).
            2 => {
                let t = token_starts(&s);
                let i = t[rng.below(t.len())];
                let end = (i + 1 + rng.below(400)).min(b.len());
                let times = if rng.chance(0.1) { 50 + rng.below(500) } else { 1 + rng.below(3) };
                let mut v = b[..end].to_vec();
                for _ in 0..times {
                    v.extend_from_slice(&b[i..end]);
                }
                v.extend_from_slice(&b[end..]);
                v
            }
            // A number replaced by an extreme.
            3 | 4 => {
                let spans = number_spans(&s);
                if spans.is_empty() {
                    continue;
                }
                let (i, j) = spans[rng.below(spans.len())];
                [&b[..i], pick(rng, &EXTREMES).as_bytes(), &b[j..]].concat()
            }
            // Deep nesting.
            5 => {
                let depth = [10, 63, 65, 200, 5000][rng.below(5)];
                let (open, close) = if json { ("[".repeat(depth), "]".repeat(depth)) } else { ("<a>".repeat(depth), "</a>".repeat(depth)) };
                [&b[..at], open.as_bytes(), close.as_bytes(), &b[at..]].concat()
            }
            // Entities, markup, known-bad elements.
            6 | 7 => [&b[..at], pick(rng, &SNIPPETS).as_bytes(), &b[at..]].concat(),
            // A DTD in front (or a JSON oddity).
            _ => {
                if json {
                    [&b[..at], pick(rng, &["null", "1e400", "-0", "\"\\ud800\"", "{}", "[]", "\"x\":1,"]).as_bytes(), &b[at..]].concat()
                } else {
                    [pick(rng, &DTDS).as_bytes(), b"\n", &b[..]].concat()
                }
            }
        };
        s = String::from_utf8_lossy(&new).into_owned();
    }
    s
}

fn finite3(m: &Matrix3<f64>) -> bool {
    m.iter().all(|x| x.is_finite())
}

/// Positive semidefinite and triangle inequality, checked independently of the crate (scaled
/// eigenvalues, loose tolerance).
fn physical(i: &Inertia) -> Result<(), String> {
    if !(i.mass.is_finite() && i.mass >= 0.0) {
        return Err(format!("mass {}", i.mass));
    }
    if !i.com.iter().all(|x| x.is_finite()) || !finite3(&i.rotational) {
        return Err(format!("non-finite inertia {i:?}"));
    }
    let scale = i.rotational.abs().max();
    if scale == 0.0 {
        return Ok(());
    }
    let mut l: Vec<f64> = SymmetricEigen::new(i.rotational / scale).eigenvalues.iter().copied().collect();
    l.sort_by(f64::total_cmp);
    if l[0] < -1e-5 || l[2] > l[0] + l[1] + 1e-5 {
        return Err(format!("inertia not physical, scaled moments {l:?} x {scale:e}"));
    }
    if !i.spatial_matrix().iter().all(|x| x.is_finite()) {
        return Err("spatial inertia overflows".into());
    }
    Ok(())
}

/// What every accepted model must satisfy.
fn check_accepted(m: &Model, json: bool) -> Result<(), String> {
    physical(m.base_inertia()).map_err(|e| format!("base: {e}"))?;
    for b in m.bodies() {
        physical(&b.inertia).map_err(|e| format!("body {}: {e}", b.name))?;
        let j = &b.joint;
        if !j.axis.iter().all(|x| x.is_finite()) || (j.axis.norm() - 1.0).abs() >= 1e-12 {
            return Err(format!("joint {}: axis {:?}", j.name, j.axis));
        }
        let p = &j.placement;
        if !p.translation.vector.iter().all(|x| x.is_finite()) || !p.rotation.coords.iter().all(|x| x.is_finite()) {
            return Err(format!("joint {}: placement {p:?}", j.name));
        }
        let l = &j.limits;
        if [l.lower, l.upper, l.velocity, l.effort].iter().any(|x| x.is_nan()) || l.lower > l.upper || l.velocity < 0.0 || l.effort < 0.0 {
            return Err(format!("joint {}: limits {l:?}", j.name));
        }
    }
    if !m.frames().iter().all(|f| f.placement.translation.vector.iter().all(|x| x.is_finite())) {
        return Err("a frame placement is not finite".into());
    }
    if !m.total_mass().is_finite() {
        return Err(format!("total mass {}", m.total_mass()));
    }
    // What was accepted must be written and read back (JSON can hold names, e.g. with control
    // characters, and continuous-joint position limits that URDF cannot).
    Model::from_json(&m.to_json()).map_err(|e| format!("JSON round trip fails: {e}"))?;
    if !json {
        let back = Model::from_urdf_str(&m.to_urdf_string(), m.base()).map_err(|e| format!("URDF round trip fails: {e}"))?;
        if back.description() != m.description() {
            return Err(format!("URDF round trip changes the description:\n{:?}\n{:?}", m.description(), back.description()));
        }
    }
    Ok(())
}

fn check_error(e: &ModelError) -> Result<(), String> {
    if e.to_string().trim().is_empty() { Err(format!("empty message for {e:?}")) } else { Ok(()) }
}

fn show(input: &str) -> String {
    if input.len() <= 4000 {
        return input.to_owned();
    }
    let mut cut = 4000;
    while !input.is_char_boundary(cut) {
        cut -= 1;
    }
    format!("{}... ({} bytes)", &input[..cut], input.len())
}

/// Runs mutated `corpus` texts through `load` until the budget is spent.
fn fuzz(what: &str, corpus: &[String], json: bool, load: impl Fn(&str) -> Result<Model, ModelError>) {
    let first = env_u64("SPACEARM_FUZZ_SEED", 1);
    let (start, budget) = (Instant::now(), budget());
    let (mut cases, mut accepted) = (0u64, 0u64);
    loop {
        let seed = first + cases;
        let mut rng = Rng::new(seed);
        let source = &corpus[rng.below(corpus.len())];
        let input = mutate(&mut rng, source, json);
        let outcome = catch_unwind(AssertUnwindSafe(|| load(&input)));
        let verdict = match outcome {
            Err(_) => Err("panicked".to_owned()),
            Ok(Err(e)) => check_error(&e),
            Ok(Ok(m)) => {
                accepted += 1;
                catch_unwind(AssertUnwindSafe(|| check_accepted(&m, json))).unwrap_or_else(|_| Err("checking the accepted model panicked".into()))
            }
        };
        if let Err(why) = verdict {
            panic!("{what} fuzz case seed {seed} (SPACEARM_FUZZ_SEED={seed} SPACEARM_FUZZ_SECS=0 to replay): {why}\ninput:\n{}", show(&input));
        }
        cases += 1;
        if start.elapsed() >= budget {
            break;
        }
    }
    println!("{what}: {cases} cases in {:.1} s, {accepted} accepted, seeds {first}..{}", start.elapsed().as_secs_f64(), first + cases);
}

fn urdf_corpus() -> Vec<String> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let mut corpus: Vec<String> = [
        "examples/models/sat7.urdf",
        "examples/models/jumping_leg.urdf",
        "crates/spacearm-model/tests/data/roundtrip.urdf",
        "crates/spacearm-model/tests/data/two_arm.urdf",
    ]
    .iter()
    .map(|p| std::fs::read_to_string(format!("{root}/{p}")).unwrap())
    .collect();
    corpus.push(random_tree(7, 6, Base::Floating).to_urdf_string());
    for text in &corpus {
        Model::from_urdf_str(text, Base::Floating).unwrap();
    }
    corpus
}

#[test]
fn fuzz_urdf_loading() {
    fuzz("URDF", &urdf_corpus(), false, |s| Model::from_urdf_str(s, Base::Floating));
}

#[test]
fn fuzz_json_loading() {
    let corpus: Vec<String> = urdf_corpus().iter().map(|u| Model::from_urdf_str(u, Base::Fixed).unwrap().to_json()).collect();
    fuzz("JSON", &corpus, true, Model::from_json);
}
