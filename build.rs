//! Build script: records the git commit dvti is built from as `DVTI_GIT_COMMIT`, for the
//! bundle manifest.
//!
//! The commit is fixed when the binary is built, not asked of git when it runs: a run must not
//! touch the checkout it was built in (git takes that checkout's index lock), and an installed
//! binary must report its own commit, not whatever tree happens to sit at the build path.
//!
//! The value is `<40 hex digits>`, with `-dirty` when tracked files that go into the binary
//! (see [`SOURCES`]) have uncommitted changes, or `unknown` outside a git checkout or without
//! git. A packager building from a tarball may set `DVTI_GIT_COMMIT` in the environment.
//!
//! Cargo re-runs this script when HEAD moves (`HEAD`, the branch's ref file or `packed-refs`),
//! when the index changes (staging, committing) or when a source file changes, and otherwise
//! not, so an unchanged tree is not rebuilt.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// What goes into the binary: edits here make the build `-dirty` and re-run this script.
const SOURCES: &[&str] = &[
    "src",
    "crates",
    "stdlib",
    "grammar",
    "Cargo.toml",
    "Cargo.lock",
    "build.rs",
];

fn main() {
    println!("cargo:rerun-if-env-changed=DVTI_GIT_COMMIT");
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    for s in SOURCES {
        if root.join(s).exists() {
            println!("cargo:rerun-if-changed={s}");
        }
    }
    let commit = match std::env::var("DVTI_GIT_COMMIT") {
        Ok(c) if !c.trim().is_empty() => c.trim().to_owned(),
        _ => {
            for p in git_paths(&root) {
                println!("cargo:rerun-if-changed={}", p.display());
            }
            commit(&root)
        }
    };
    println!("cargo:rustc-env=DVTI_GIT_COMMIT={commit}");
}

/// Runs git in `dir` without optional locks (so it never writes the index, which would both
/// race with the user's git and make this script re-run forever).
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("--no-optional-locks")
        .arg("-C")
        .arg(dir)
        .args(args)
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

/// The commit and its `-dirty` mark, or `unknown`.
fn commit(root: &Path) -> String {
    let Some(hash) = git(root, &["rev-parse", "HEAD"]) else {
        return "unknown".into();
    };
    if hash.len() != 40 || !hash.bytes().all(|c| c.is_ascii_hexdigit()) {
        return "unknown".into();
    }
    let mut args = vec!["status", "--porcelain", "--untracked-files=no", "--"];
    args.extend_from_slice(SOURCES);
    match git(root, &args) {
        Some(s) if s.is_empty() => hash,
        Some(_) => format!("{hash}-dirty"),
        None => hash,
    }
}

/// The git files whose change means HEAD or the index changed. Only existing files are listed:
/// Cargo re-runs a script on every build for a path that does not exist. When the branch's
/// ref is packed, the next commit writes the loose ref and the index, and the index is watched.
fn git_paths(root: &Path) -> Vec<PathBuf> {
    let mut names = vec!["HEAD".to_owned(), "index".to_owned()];
    match git(root, &["symbolic-ref", "-q", "HEAD"]) {
        Some(r) if !r.is_empty() => {
            names.push(r);
            names.push("packed-refs".into());
        }
        _ => {}
    }
    names
        .iter()
        .filter_map(|n| git(root, &["rev-parse", "--git-path", n]))
        // Older gits print the path relative to the directory git ran in.
        .map(|p| root.join(p))
        .filter(|p| p.exists())
        .collect()
}
