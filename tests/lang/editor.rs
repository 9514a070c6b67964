//! One end-to-end test in a real editor: headless Neovim (Debian's package) with its built-in
//! LSP client attached to `dvti lsp`, opening a scenario with an error; the diagnostic must
//! arrive in the editor. `.ci/run` installs Neovim and sets `DVTI_REQUIRE_NVIM=1`, which
//! makes a missing `nvim` a failure instead of a skip.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn nvim() -> Option<PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|d| Path::new(d).join("nvim"))
        .find(|p| p.is_file())
}

#[test]
fn neovim_shows_the_diagnostic_of_dvti_lsp() {
    let Some(nvim) = nvim() else {
        assert!(
            std::env::var_os("DVTI_REQUIRE_NVIM").is_none(),
            "nvim not found but DVTI_REQUIRE_NVIM is set"
        );
        println!("skipped: nvim not found (.ci/run installs it)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/table1_zimmermann.dvti"
    ))
    .unwrap()
    .replace("spacing = 600 mm", "spacng = 600 mm");
    let file = dir.path().join("t1.dvti");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("diagnostics.txt");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/lang/editor/nvim_diagnostics.lua"
    );
    let mut child = Command::new(nvim)
        .args(["--headless", "--clean", "-n", "-c"])
        .arg(format!("luafile {script}"))
        .env("DVTI_BIN", env!("CARGO_BIN_EXE_dvti"))
        .env("DVTI_FILE", &file)
        .env("DVTI_OUT", &out)
        .env("HOME", dir.path())
        .env("XDG_STATE_HOME", dir.path())
        .env("XDG_DATA_HOME", dir.path())
        .current_dir(dir.path())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(90) {
            let _ = child.kill();
            panic!("nvim did not finish within 90 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let got = std::fs::read_to_string(&out).expect("the script writes the diagnostics");
    assert!(
        got.contains("dvti::unknown_field")
            && got.contains("has no field `spacng`")
            && got.contains("did you mean `spacing`?"),
        "{got}"
    );
    // Line 17 (0-based 16), column 4: where `spacng` is written.
    assert!(got.lines().any(|l| l.starts_with("16:4 ")), "{got}");
}
