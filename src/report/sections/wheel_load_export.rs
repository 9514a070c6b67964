//! The wheel-load time series as CSV (`reports = [wheel_load_export]`): the format
//! `wheel_load_series(…)` reads back as a measurement for the loop.
//!
//! Columns: `t_s` (time since the run's start), `x_m` (position of the vehicle reference),
//! then per wheel `<wheel>_kn` (the low-pass filtered wheel load, kN) and `<wheel>_raw_kn`
//! (the unfiltered contact force, point-sampled at the output rate as a measuring wheelset
//! without anti-alias filter would record it). `#` lines before the header state the scenario,
//! sample rate, integration step and filter. Loads to 0.1 N, times to 1 µs.

use crate::exec::dynamics::SimulationResult;

/// The export's file name and text.
pub fn wheel_load_csv(scenario: &str, r: &SimulationResult) -> (String, String) {
    let mut out = String::new();
    out.push_str(&format!(
        "# dvti wheel-load series of scenario {scenario}\n"
    ));
    out.push_str(&format!("# sample_rate_hz = {}\n", r.output_rate_hz));
    out.push_str(&format!(
        "# integration step {} s; <wheel>_raw_kn: one contact-force sample every {} steps\n",
        r.dt_s, r.decimation
    ));
    match r.filter {
        Some((fc, order)) => out.push_str(&format!(
            "# <wheel>_kn: Butterworth low-pass {fc} Hz, order {order}, zero phase\n"
        )),
        None => out.push_str("# <wheel>_kn: unfiltered (quasi-static run)\n"),
    }
    let raw = r.raw_force.len() == r.wheels.len() && !r.raw_force.is_empty();
    let mut header = vec!["t_s".to_string(), "x_m".to_string()];
    for w in &r.wheels {
        header.push(format!("{}_kn", w.wheel));
        if raw {
            header.push(format!("{}_raw_kn", w.wheel));
        }
    }
    out.push_str(&header.join(","));
    out.push('\n');
    for (i, x) in r.position.iter().enumerate() {
        let mut row = vec![
            format!("{:.6}", i as f64 / r.output_rate_hz),
            format!("{x:.4}"),
        ];
        for (k, f) in r.force.iter().enumerate() {
            row.push(format!(
                "{:.4}",
                f.get(i).copied().unwrap_or(f64::NAN) / 1e3
            ));
            if raw {
                let v = r.raw_force[k].get(i).copied().unwrap_or(f64::NAN);
                row.push(format!("{:.4}", v / 1e3));
            }
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    (
        format!("{}_wheel_load.csv", super::file_id(scenario, 'd')),
        out,
    )
}
