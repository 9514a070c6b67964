//! Benchmarks of the stage cache, shards, merge and Slurm sizing (figures in the README).
//!
//! ```sh
//! cargo run --example bench_scale -- plan 20000        # plan of 20 000 segments × 7 speeds
//! cargo run --example bench_scale -- gen 500 1 net.dvti # a 500-segment file (1 speed)
//! cargo run --example bench_scale -- table37           # cold/warm cache, 4 shards, merge
//! ```

use dvti::exec::build_graph;
use dvti::plan::{Options, Store};
use dvti::scale::{self, shard};
use std::time::Instant;

const SPEEDS: [(u32, u32); 7] = [
    (80, 250),
    (120, 400),
    (160, 500),
    (200, 600),
    (250, 700),
    (300, 800),
    (350, 1000),
];

/// A network of `n` track segments, each a study over the first `speeds` speeds on its own
/// drawn stiffness (a stand-in seeded by the segment number).
fn network(n: usize, speeds: usize) -> String {
    let mut s = String::from(
        "use stdlib.vehicles.locomotive_bobo\nuse stdlib.rails.r60e2\nuse stdlib.pads.zw700\n\
         use stdlib.sleepers.b70\n\ntrack uniform {\n  rail = r60e2\n  spacing = 600 mm\n  seats = 20\n  \
         boundary_seats = 5\n  pad = zw700\n  sleeper = b70\n  ballast {\n    modulus = 50 N/mm^2\n    \
         thickness = 300 mm\n    area = b70.area\n  }\n}\n\nscenario base {\n  model = flexible\n  \
         vehicle = locomotive_bobo\n  track = uniform\n  speed = 100 km/h\n  wheel_load = 105 kN\n  \
         track_modes = 30\n  track_damping = modal\n  track_position = 40 m\n  run_length = 60 m\n  \
         reports = [wheel_load_statistics]\n}\n",
    );
    let sp: Vec<String> = SPEEDS[..speeds]
        .iter()
        .map(|(v, _)| format!("{v} km/h"))
        .collect();
    let fr: Vec<String> = SPEEDS[..speeds]
        .iter()
        .map(|(_, f)| format!("{f} Hz"))
        .collect();
    for i in 0..n {
        let sd = 0.05 + 0.3 * ((i * 37) % 100) as f64 / 100.0;
        s.push_str(&format!(
            "\nlet seg{i}_z = stand_in(sd = {sd:.3} mm, mean = 1.05 mm, seats = 20, seed = {})\n\
             study seg{i} {{\n  base = base\n  x {{\n    speed = [{}]\n    simulation_frequency = [{}]\n  }}\n  \
             z {{\n    stiffness = [seg{i}_z]\n  }}\n  runs = [grid(x = 1 .. {speeds}, y = 0, z = 1)]\n  \
             reports = [dlf_table]\n}}\n",
            1000 + i,
            sp.join(", "),
            fr.join(", ")
        ));
    }
    s
}

fn plan(n: usize) {
    let t0 = Instant::now();
    let text = network(n, 7);
    let checked = dvti::resolve::check_source("network.dvti", &text, None);
    assert!(!checked.has_errors(), "the generated network checks");
    let m = checked.modules.first().expect("module");
    let t_check = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let g = build_graph(m);
    let t_graph = t1.elapsed().as_secs_f64();
    let runs = shard::runs(&g).len();
    println!(
        "plan of {n} segments × 7 speeds: {runs} runs, {} stages; check {t_check:.1} s, graph {t_graph:.1} s",
        g.graph.len()
    );
    let all = scale::slurm::resources(&g, &scale::used(&g), 1);
    println!(
        "  whole network: {:.3e} flop, peak {:.0} MiB on one core",
        all.flops,
        all.peak_bytes / 1048576.0
    );
    for tasks in [100, 1000] {
        let t = Instant::now();
        let r = scale::slurm::task_resources(&g, tasks, 1);
        println!(
            "  {tasks} tasks: each ≤ {:.3e} flop, asks {} MiB and {} min (sized in {:.1} s)",
            r.flops,
            r.mem_mib,
            r.minutes,
            t.elapsed().as_secs_f64()
        );
    }
}

fn table37() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/table37_study.dvti");
    let checked = dvti::resolve::check_files(&[std::path::Path::new(path)]);
    let m = checked.modules.first().expect("module");
    let text = std::fs::read_to_string(path).expect("scenario");
    let key = scale::sources_key(&checked.sources);
    let g = build_graph(m);
    let tmp = std::env::temp_dir().join(format!("dvti-bench-scale-{}", std::process::id()));
    let cache = Store::open(&tmp.join("cache")).expect("cache");
    let t = Instant::now();
    scale::build_bundle(m, &text, &g, &key, Some(&cache), &[]).expect("cold");
    let cold = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (_, done) = scale::build_bundle(m, &text, &g, &key, Some(&cache), &[]).expect("warm");
    let warm = t.elapsed().as_secs_f64();
    println!(
        "table37 ({} runs): cold {cold:.1} s, warm {warm:.2} s ({:.2} % of cold, {} stages computed)",
        shard::runs(&g).len(),
        100.0 * warm / cold,
        done.computed()
    );
    let mut stores = Vec::new();
    for index in 0..4 {
        let s = shard::ShardId { index, count: 4 };
        let (scope, _) = shard::scope(&g, s);
        let sink = Store::open(&tmp.join(format!("shard-{index}"))).expect("shard store");
        let opts = Options {
            scope: Some(scope.clone()),
            demand: Some(
                scale::reported(&g)
                    .into_iter()
                    .filter(|i| scope.contains(i))
                    .collect(),
            ),
            read: Vec::new(),
            write: None,
            sink: Some(&sink),
            sources: key.clone(),
            producer: scale::producer(),
        };
        let t = Instant::now();
        let d = dvti::exec::runner::run_with(&g.graph, &g.name, &opts).expect("shard");
        println!(
            "  shard {s}: {} stages computed in {:.1} s",
            d.computed(),
            t.elapsed().as_secs_f64()
        );
        stores.push(sink);
    }
    let t = Instant::now();
    let (_, done) = scale::build_bundle(m, &text, &g, &key, None, &stores).expect("merge");
    println!(
        "  merge of 4 shards: {:.2} s, {} stages computed",
        t.elapsed().as_secs_f64(),
        done.computed()
    );
    let _ = std::fs::remove_dir_all(&tmp);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("plan") => plan(args.get(1).and_then(|a| a.parse().ok()).unwrap_or(20000)),
        Some("gen") => {
            let n = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(500);
            let speeds = args
                .get(2)
                .and_then(|a| a.parse().ok())
                .unwrap_or(1usize)
                .clamp(1, 7);
            let out = args.get(3).map_or("network.dvti", String::as_str);
            std::fs::write(out, network(n, speeds)).expect("write");
            println!("wrote {out}: {n} segments × {speeds} speeds");
        }
        Some("table37") => table37(),
        _ => eprintln!("usage: bench_scale plan N | gen N SPEEDS FILE | table37"),
    }
}
