//! A property campaign: random mutations of the shipped scenarios, stdlib, fixtures and data
//! files through the parser, formatter, resolver, every reader and `dvti check` (in process
//! and, for a share of the cases, as the real binary). No case may panic, abort, hang, or
//! render a diagnostic that fails.
//!
//! CI runs it for a few seconds. The campaign proper:
//!
//! ```sh
//! DVTI_CAMPAIGN_SECS=600 cargo test --release --test reliability campaign -- --nocapture
//! ```
//!
//! `DVTI_CAMPAIGN_SEED` picks another sequence; a failure prints the seed, the case and the
//! path of the input it saved, so it can be replayed.

use dvti::data::excitation::{parse_excitation, LengthUnit};
use dvti::data::strain::{parse_allocation, parse_strain_record};
use dvti::data::wagon::parse_wagon;
use dvti::data::{parse_benkelman, parse_wheel_load};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A deterministic generator (SplitMix64): the campaign replays from its seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1e300",
    "-1e300",
    "1e-300",
    "1e309",
    "NaN",
    "inf",
    "100000000",
    "4294967296",
    "18446744073709551616",
    "0.0000001",
    "-1",
    "3.",
    ".5",
    "1e",
    "0x10",
    "99999999999999999999",
];
const UNITS: &[&str] = &[
    "mm", "m", "km", "km/h", "kN", "N", "t", "kg", "Hz", "ms", "s", "%", "kN/mm", "N/mm^2", "MN/m",
    "mm^2", "rad", "", "furlong",
];
const TOKENS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    "=",
    ",",
    "..",
    ".",
    "\"",
    "//",
    "/*",
    "*/",
    "extends",
    "use",
    "let",
    "scenario",
    "track",
    "study",
    "loop",
    "effect",
    "stdlib.",
    "+",
    "-",
    "*",
    "/",
    "^",
    "\n",
    "\r",
    "\r\n",
    "\t",
    "\u{0}",
    "\u{1b}[2J",
    "\u{202e}",
    "é",
    "🚆",
];
const HOSTILE_PATHS: &[&str] = &[
    "/dev/zero",
    "/dev/urandom",
    "/dev/null",
    "/proc/self/environ",
    "/bin/ls",
    "/",
    ".",
    "does/not/exist.csv",
    "fifo",
    "folder",
    "big.csv",
    "../../shared/data/section4_inside.csv",
    "",
    "\u{1b}]0;PWNED\u{7}",
];

/// One mutation of a scenario text, keeping most of it so the resolver gets deep.
fn mutate_source(text: &str, rng: &mut Rng) -> String {
    let mut s = text.to_string();
    for _ in 0..1 + rng.below(3) {
        let lines: Vec<&str> = s.split_inclusive('\n').collect();
        let n = lines.len().max(1);
        let k = rng.below(n);
        s = match rng.below(9) {
            // A number replaced by an extreme one.
            0 => replace_nth(
                &s,
                rng,
                |c| c.is_ascii_digit(),
                |r| r.pick(NUMBERS).to_string(),
            ),
            // A unit replaced by another.
            1 => {
                let u = rng.pick(UNITS).to_string();
                replace_word_after_number(&s, rng, &u)
            }
            2 => lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect(),
            3 => lines
                .iter()
                .enumerate()
                .flat_map(|(i, l)| if i == k { vec![*l, *l] } else { vec![*l] })
                .collect(),
            4 => {
                let at = char_boundary(&s, rng.below(s.len() + 1));
                format!("{}{}{}", &s[..at], rng.pick(TOKENS), &s[at..])
            }
            5 => match rng.below(3) {
                0 => s.replace('\n', "\r"),
                1 => s.replace('\n', "\r\n"),
                _ => s.replace("\n", "\n\n"),
            },
            6 => {
                let at = char_boundary(&s, rng.below(s.len() + 1));
                s[..at].to_string()
            }
            // A string literal (a path) replaced by a hostile one.
            7 => replace_string_literal(&s, rng),
            _ => {
                let mut b = s.into_bytes();
                if !b.is_empty() {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
                String::from_utf8_lossy(&b).into_owned()
            }
        };
    }
    s
}

fn char_boundary(s: &str, mut at: usize) -> usize {
    at = at.min(s.len());
    while !s.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn replace_nth(
    s: &str,
    rng: &mut Rng,
    start: impl Fn(char) -> bool,
    with: impl Fn(&mut Rng) -> String,
) -> String {
    let starts: Vec<usize> = s
        .char_indices()
        .filter(|(i, c)| start(*c) && !s[..*i].ends_with(|p: char| p.is_ascii_alphanumeric()))
        .map(|(i, _)| i)
        .collect();
    if starts.is_empty() {
        return s.to_string();
    }
    let a = *rng.pick(&starts);
    let len = s[a..]
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e'))
        .unwrap_or(s.len() - a);
    format!("{}{}{}", &s[..a], with(rng), &s[a + len..])
}

fn replace_word_after_number(s: &str, rng: &mut Rng, unit: &str) -> String {
    let spots: Vec<usize> = s
        .match_indices(|c: char| c.is_ascii_digit())
        .filter(|(i, _)| s[i + 1..].starts_with(' '))
        .map(|(i, _)| i + 2)
        .filter(|&i| s[i..].starts_with(|c: char| c.is_ascii_alphabetic() || c == '%'))
        .collect();
    if spots.is_empty() {
        return s.to_string();
    }
    let a = *rng.pick(&spots);
    let len = s[a..]
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '/' || c == '^' || c == '%'))
        .unwrap_or(s.len() - a);
    format!("{}{unit}{}", &s[..a], &s[a + len..])
}

fn replace_string_literal(s: &str, rng: &mut Rng) -> String {
    let quotes: Vec<usize> = s.match_indices('"').map(|(i, _)| i).collect();
    if quotes.len() < 2 {
        return s.to_string();
    }
    let k = rng.below(quotes.len() / 2) * 2;
    let (a, b) = (quotes[k], quotes[k + 1]);
    format!("{}\"{}\"{}", &s[..a], rng.pick(HOSTILE_PATHS), &s[b + 1..])
}

/// One mutation of a data file: byte damage or a value replaced by an extreme one.
fn mutate_data(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes).into_owned();
    match rng.below(4) {
        0 => replace_nth(
            &text,
            rng,
            |c| c.is_ascii_digit(),
            |r| r.pick(NUMBERS).to_string(),
        )
        .into_bytes(),
        1 => text
            .lines()
            .map(|l| {
                if l.contains(',') {
                    l.replace(|c: char| c.is_ascii_digit(), "0")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join(if rng.below(2) == 0 { "\n" } else { "\r" })
            .into_bytes(),
        2 => {
            let mut b = bytes.to_vec();
            let at = rng.below(b.len() + 1);
            let junk: &[&[u8]] = &[
                b"\x1b[2J\x1b]0;PWNED\x07",
                b"\0\0\0",
                b"\xff\xfe",
                b",,,,",
                b"\r\n",
            ];
            b.splice(at..at, rng.pick(junk).iter().copied());
            b
        }
        _ => {
            let mut b = bytes.to_vec();
            let cut = rng.below(b.len() + 1);
            b.truncate(cut);
            b
        }
    }
}

/// The files a campaign draws from, and a work tree where relative paths resolve as in the
/// repository (`<root>/work/main/scenarios` next to `<root>/work/shared/data`).
struct Corpus {
    sources: Vec<(PathBuf, String)>,
    data: Vec<(String, Vec<u8>)>,
    root: tempfile::TempDir,
}

impl Corpus {
    fn load() -> Corpus {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut sources = Vec::new();
        for dir in ["scenarios", "stdlib", "tests/fixtures/errors"] {
            let mut files: Vec<PathBuf> = std::fs::read_dir(repo.join(dir))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "dvti"))
                .collect();
            files.sort();
            for f in files {
                sources.push((f.clone(), std::fs::read_to_string(&f).unwrap()));
            }
        }
        let root = tempfile::tempdir().unwrap();
        let scen = root.path().join("work/main/scenarios");
        let data_dir = root.path().join("work/shared/data");
        std::fs::create_dir_all(&scen).unwrap();
        std::fs::create_dir_all(&data_dir).unwrap();
        let mut data = Vec::new();
        for e in std::fs::read_dir(repo.join("../shared/data")).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                let bytes = std::fs::read(&p).unwrap();
                std::fs::write(data_dir.join(&name), &bytes).unwrap();
                data.push((name, bytes));
            }
        }
        data.sort();
        copy_dir(&repo.join("scenarios/data"), &scen.join("data"));
        for (p, text) in &sources {
            if p.parent().is_some_and(|d| d.ends_with("scenarios")) {
                std::fs::write(scen.join(p.file_name().unwrap()), text).unwrap();
            }
        }
        // Hostile neighbours a mutated path may name.
        std::fs::create_dir_all(scen.join("folder")).unwrap();
        let big = std::fs::File::create(scen.join("big.csv")).unwrap();
        big.set_len(3 << 30).unwrap(); // sparse: 3 GiB of zeros that take no disk
        let _ = Command::new("mkfifo").arg(scen.join("fifo")).status();
        Corpus {
            sources,
            data,
            root,
        }
    }

    fn scenarios_dir(&self) -> PathBuf {
        self.root.path().join("work/main/scenarios")
    }
}

fn copy_dir(from: &Path, to: &Path) {
    let Ok(rd) = std::fs::read_dir(from) else {
        return;
    };
    std::fs::create_dir_all(to).unwrap();
    for e in rd {
        let p = e.unwrap().path();
        if p.is_dir() {
            copy_dir(&p, &to.join(p.file_name().unwrap()));
        } else {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
}

/// Cases whose file resolved without an error (so the budget check ran on it too).
static CLEAN: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Everything `dvti check` does with a file, in process, plus the formatter; renders every
/// diagnostic.
fn check_in_process(path: &Path, text: &str) {
    let checked = dvti::resolve::check_files(&[path]);
    if !checked.has_errors() {
        CLEAN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
    let _ = dvti::diag::render_plain(&checked.diagnostics);
    if !checked.has_errors() {
        let budget = dvti::exec::budget::Budget::machine();
        for m in &checked.modules {
            let d = dvti::exec::budget::check(m, &budget, 2);
            let d: Vec<_> = d.into_iter().map(|d| checked.sources.finish(d)).collect();
            let _ = dvti::diag::render_plain(&d);
        }
    }
    if let Ok(f) = dvti::syntax::format_source(text) {
        let again = dvti::syntax::format_source(&f).expect("formatted text parses");
        assert_eq!(again, f, "formatting is idempotent");
    }
}

fn all_readers(name: &str, bytes: &[u8]) {
    let render = |e: &dvti::data::DataError| {
        for p in e.all() {
            let mut out = String::new();
            let h = miette::GraphicalReportHandler::new_themed(
                miette::GraphicalTheme::unicode_nocolor(),
            );
            h.render_report(&mut out, p)
                .expect("data diagnostic renders");
        }
    };
    let results = [
        parse_benkelman(name, bytes).map(|_| ()),
        parse_wagon(name, bytes).map(|_| ()),
        parse_strain_record(name, bytes).map(|_| ()),
        parse_allocation(name, bytes).map(|_| ()),
        parse_excitation(name, bytes, Some(LengthUnit::Mm)).map(|_| ()),
        parse_wheel_load(name, bytes, "ws1.right", false).map(|_| ()),
    ];
    for r in results {
        if let Err(e) = r {
            render(&e);
        }
    }
}

/// Runs `f` on a thread; fails if it panics or takes longer than `limit`.
fn guarded(what: &str, limit: Duration, f: impl FnOnce() + Send + 'static) -> Result<(), String> {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            let _ = tx.send(r.is_ok());
        })
        .unwrap();
    match rx.recv_timeout(limit) {
        Ok(true) => Ok(()),
        Ok(false) => Err(format!("{what}: panicked")),
        Err(_) => Err(format!("{what}: no answer within {limit:?} (hang)")),
    }
}

/// The real binary on one file: it must exit 0 or 1 within the limit (no abort, no signal).
fn check_binary(path: &Path, limit: Duration) -> Result<(), String> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dvti"))
        .arg("check")
        .arg(path)
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            return match status.code() {
                Some(0) | Some(1) => Ok(()),
                other => Err(format!(
                    "`dvti check` ended with {other:?} (abort or signal)"
                )),
            };
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "`dvti check` did not finish within {limit:?} (hang)"
            ));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn campaign_over_mutated_inputs() {
    let secs = env_u64("DVTI_CAMPAIGN_SECS", 6);
    let seed = env_u64("DVTI_CAMPAIGN_SEED", 20261218);
    let corpus = Corpus::load();
    let dir = corpus.scenarios_dir();
    let mut rng = Rng(seed);
    let t0 = Instant::now();
    let (mut cases, mut binary_runs) = (0u64, 0u64);
    let limit = Duration::from_secs(20);
    while t0.elapsed() < Duration::from_secs(secs) {
        cases += 1;
        let case_file = dir.join(format!("case_{}.dvti", cases % 4));
        let outcome = if rng.below(4) == 0 {
            // A data file: mutated in place of the original, read by a scenario that names it.
            let (name, bytes) = rng.pick(&corpus.data).clone();
            let mutated = mutate_data(&bytes, &mut rng);
            let data_path = corpus.root.path().join("work/shared/data").join(&name);
            std::fs::write(&data_path, &mutated).unwrap();
            let m2 = mutated.clone();
            let n2 = name.clone();
            let r = guarded(&format!("readers on mutated {name}"), limit, move || {
                all_readers(&n2, &m2)
            });
            let scen = dir.join("section4_calibration.dvti");
            let r = r.and_then(|_| {
                let text = std::fs::read_to_string(&scen).unwrap();
                guarded("check with mutated data", limit, move || {
                    check_in_process(&scen, &text)
                })
            });
            std::fs::write(&data_path, &bytes).unwrap();
            r.map_err(|e| (e, name, mutated))
        } else {
            let (orig, text) = rng.pick(&corpus.sources).clone();
            let mutated = mutate_source(&text, &mut rng);
            std::fs::write(&case_file, &mutated).unwrap();
            let (p, t) = (case_file.clone(), mutated.clone());
            let mut r = guarded(
                &format!("check of a mutated {}", orig.display()),
                limit,
                move || check_in_process(&p, &t),
            );
            if r.is_ok() && rng.below(16) == 0 {
                binary_runs += 1;
                r = check_binary(&case_file, limit);
            }
            r.map_err(|e| (e, orig.display().to_string(), mutated.into_bytes()))
        };
        if let Err((e, from, input)) = outcome {
            let keep = std::env::temp_dir().join(format!("dvti_campaign_{seed}_{cases}.input"));
            let _ = std::fs::write(&keep, &input);
            panic!(
                "case {cases} (seed {seed}, from {from}): {e}; input saved to {}",
                keep.display()
            );
        }
    }
    eprintln!(
        "campaign: {cases} cases ({binary_runs} through the binary, {} resolved without error) \
         in {:.0} s, seed {seed}, no panic, abort or hang",
        CLEAN.load(std::sync::atomic::Ordering::Relaxed),
        t0.elapsed().as_secs_f64()
    );
    assert!(cases > 10, "the campaign ran");
}
