//! Diagnostics latency of `dvti lsp` on a 2 000-line scenario file: how long the server's
//! check of a document takes after an edit (the first check warms the stdlib; later ones are
//! what a user waits for while typing). Run: `cargo run --release --example lsp_latency`.

use std::time::Instant;

fn main() {
    let table1 = include_str!("../scenarios/table1_zimmermann.dvti");
    let body: String = table1
        .lines()
        .skip_while(|l| !l.starts_with("scenario "))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut text: String = table1
        .lines()
        .filter(|l| l.starts_with("use "))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut n = 0;
    while text.lines().count() < 2000 {
        text.push_str(&body.replace("scenario table1_zimmermann", &format!("scenario t{n}")));
        n += 1;
    }
    let lines = text.lines().count();
    let dir = std::env::temp_dir();
    let path = dir.join("dvti_lsp_latency.dvti");
    let uri: lsp_types::Uri = format!("file://{}", path.display()).parse().expect("uri");
    let t0 = Instant::now();
    let first = dvti::lsp::analysis::diagnostics(&uri, Some(&path), &text);
    let first_ms = t0.elapsed().as_secs_f64() * 1e3;
    assert!(first.is_empty(), "{first:?}");
    let mut times = Vec::new();
    for i in 0..20 {
        // One edit: a value on the last scenario, as a user types it.
        let edited = text.replacen(
            "wheel_load = 100 kN",
            &format!("wheel_load = {} kN", 90 + i),
            1,
        );
        let t = Instant::now();
        let d = dvti::lsp::analysis::diagnostics(&uri, Some(&path), &edited);
        times.push(t.elapsed().as_secs_f64() * 1e3);
        assert!(d.is_empty(), "{d:?}");
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{lines} lines, {n} scenarios: first check {first_ms:.1} ms; after an edit: median {:.1} ms, max {:.1} ms (20 edits)",
        times[times.len() / 2],
        times[times.len() - 1]
    );
}
