//! The study's tables in the dissertation's layouts (Tables 38–41) and the list of runs.

use super::Run;
use crate::analytic::{db1993, Db1993, TrainType, T_99_7};
use crate::exec::ExecError;
use crate::ir;
use crate::report::{Cell, Section, Table};
use dvti_dyn::DlfDefinition;

/// Track quality factor n of DB 1993 per geometry level Y, as Table 41 assigns it to the
/// hybrid runs (Y = 1, 2: very good 0.10; Y = 3: good 0.15; Y = 4: bad 0.20; Y = 5: very
/// bad 0.25). Other levels have no published class.
const TABLE41_N: [(u8, f64); 5] = [(1, 0.10), (2, 0.10), (3, 0.15), (4, 0.20), (5, 0.25)];

fn dlf_cell(v: Option<f64>) -> Cell {
    v.filter(|d| d.is_finite())
        .map_or(Cell::Empty, |d| Cell::num(d, 1))
}

fn find(runs: &[Run], x: u8, y: u8, z: u8) -> Option<&Run> {
    runs.iter().find(|r| r.x == x && r.y == y && r.z == z)
}

fn level_label(index: u8, label: &Option<String>) -> String {
    match label {
        Some(l) => format!("{index} ({l})"),
        None => index.to_string(),
    }
}

/// The runs' DLF definition, as a sentence (every run inherits the base scenario's `dlf`).
fn definition(runs: &[Run]) -> String {
    let Some(r) = runs.first() else {
        return String::new();
    };
    let what = "of the leading wheel's 20 Hz-filtered load over the run's evaluation window";
    match (r.result.dlf, r.result.declared_static_load_n) {
        (DlfDefinition::MaxOverMean, _) => format!(
            "DLF = max/mean − 1 {what} (`dlf = max_over_mean`, the dissertation's arithmetic \
             in Tables 34 and 36; never negative)"
        ),
        (DlfDefinition::MaxOverStatic, Some(q)) => format!(
            "DLF = max/static − 1 {what}, static {:.1} kN as the base scenario declares it \
             (`dlf = max_over_static`; the masses give {:.2} kN)",
            q / 1e3,
            r.result.static_load_from_masses_n() / 1e3
        ),
        (DlfDefinition::MaxOverStatic, None) => format!(
            "DLF = max/static − 1 {what}, static: each wheel's own (`dlf = max_over_static`)"
        ),
    }
}

/// Every run with its statistics.
pub(super) fn runs_section(study: &ir::Study, id: &str, runs: &[Run]) -> Section {
    let mut t = Table::new(
        format!("{id}_runs"),
        "Every run of the study: leading wheel's filtered load",
    )
    .column("XYZ", None)
    .column("V", Some("km/h"))
    .column("Y", None)
    .column("Z", None)
    .column("max", Some("kN"))
    .column("sd", Some("kN"))
    .column("CV", Some("%"))
    .column("DLF", Some("%"))
    .column("DLF_p", Some("%"))
    .column("largest DLF of all wheels", Some("%"))
    .column("findings", None);
    for r in runs {
        let geo = study
            .geometries
            .iter()
            .find(|g| g.index == r.y)
            .map_or("0".to_string(), |g| level_label(g.index, &g.label));
        let stiff = study
            .stiffnesses
            .iter()
            .find(|s| s.index == r.z)
            .map_or("0".to_string(), |s| level_label(s.index, &s.label));
        let w = r.result.reference();
        let mut notes = Vec::new();
        if r.result.above_critical_speed {
            notes.push("at/above critical speed".to_string());
        }
        if !r.result.contact_losses.is_empty() {
            notes.push(format!(
                "{} contact loss(es)",
                r.result.contact_losses.len()
            ));
        }
        t = t.row(vec![
            Cell::text(&r.code),
            Cell::num(r.speed_kmh, 0),
            Cell::text(geo),
            Cell::text(stiff),
            w.map_or(Cell::Empty, |w| Cell::num(w.max / 1e3, 1)),
            w.map_or(Cell::Empty, |w| Cell::num(w.sd / 1e3, 2)),
            w.map_or(Cell::Empty, |w| Cell::num(w.cv_percent, 1)),
            dlf_cell(w.map(|w| w.dlf_percent)),
            dlf_cell(w.and_then(|w| w.dlf_percentile_percent)),
            dlf_cell(
                r.result
                    .wheels
                    .iter()
                    .map(|w| w.dlf_percent)
                    .reduce(f64::max),
            ),
            Cell::text(notes.join("; ")),
        ]);
    }
    let settings = runs.first().map(|r| {
        let f = &r.result.frame;
        format!(
            " Statistics skip the first max(20 m, 0.5 s·V) and the last max(5 m, 0.2 s·V) of \
             each run ({:.1} m and {:.1} m for the first run); output sampling as declared per \
             speed (Table 37's simulation frequency), the filter running at the integration \
             rate before decimation.",
            f.skip_start, f.skip_end
        )
    });
    Section::new(format!("Study `{}`: DLF tables (Tables 38–41)", study.name))
        .paragraph(format!(
            "{} runs named DVTI_XYZ as in Table 37 (X speed, Y geometry, Z stiffness; 0 = no \
             excitation). {}; DLF_p from the 99.85 % quantile over the same base (the \
             percentile option).{}",
            runs.len(),
            definition(runs),
            settings.unwrap_or_default()
        ))
        .table(t)
}

/// Table 38: DLF over X × Y with Z = 0.
pub(super) fn table38(study: &ir::Study, id: &str, runs: &[Run]) -> Option<Table> {
    if !runs.iter().any(|r| r.y > 0 && r.z == 0) {
        return None;
    }
    let mut t = Table::new(
        format!("{id}_table38"),
        "DLF (%) under track geometry and speed variations, Z = 0 (Table 38 layout)",
    )
    .column("X", None)
    .column("V", Some("km/h"));
    for g in &study.geometries {
        t = t.column(format!("Y = {}", level_label(g.index, &g.label)), Some("%"));
    }
    for s in &study.speeds {
        let mut row = vec![
            Cell::num(f64::from(s.index), 0),
            Cell::num(s.speed * 3.6, 0),
        ];
        for g in &study.geometries {
            row.push(dlf_cell(find(runs, s.index, g.index, 0).map(Run::dlf)));
        }
        t = t.row(row);
    }
    Some(t)
}

/// Table 39: DLF over X × Z with Y = 0.
pub(super) fn table39(study: &ir::Study, id: &str, runs: &[Run]) -> Option<Table> {
    if !runs.iter().any(|r| r.y == 0 && r.z > 0) {
        return None;
    }
    let mut t = Table::new(
        format!("{id}_table39"),
        "DLF (%) under track stiffness and speed variations, Y = 0 (Table 39 layout)",
    )
    .column("X", None)
    .column("V", Some("km/h"));
    for z in &study.stiffnesses {
        t = t.column(format!("Z = {}", level_label(z.index, &z.label)), Some("%"));
    }
    for s in &study.speeds {
        let mut row = vec![
            Cell::num(f64::from(s.index), 0),
            Cell::num(s.speed * 3.6, 0),
        ];
        for z in &study.stiffnesses {
            row.push(dlf_cell(find(runs, s.index, 0, z.index).map(Run::dlf)));
        }
        t = t.row(row);
    }
    Some(t)
}

/// Table 40: the hybrid runs beside their partners and, when the study declares its
/// `reference`, the dissertation's printed values.
pub(super) fn table40(study: &ir::Study, id: &str, runs: &[Run]) -> Option<Table> {
    let hybrid: Vec<&Run> = runs.iter().filter(|r| r.y > 0 && r.z > 0).collect();
    if hybrid.is_empty() {
        return None;
    }
    let printed = study.reference.map(|r| r.study);
    let caption = match printed {
        Some(p) => format!(
            "Hybrid runs: DLF (%) with both excitations and with each alone (Table 40 layout); \
             the dissertation's columns are its printed {} (`reference = thesis.{}`), Δ = dvti − \
             dissertation",
            p.table, p.name
        ),
        None => "Hybrid runs: DLF (%) with both excitations and with each alone (Table 40 \
                 layout); the study declares no printed `reference` to compare with"
            .to_owned(),
    };
    let mut t = Table::new(format!("{id}_table40"), caption)
        .column("XYZ", None)
        .column("V", Some("km/h"))
        .column("Y and Z", Some("%"))
        .column("Z = 0", Some("%"))
        .column("Y = 0", Some("%"));
    if printed.is_some() {
        t = t
            .column("dissertation Y and Z", Some("%"))
            .column("dissertation Z = 0", Some("%"))
            .column("dissertation Y = 0", Some("%"))
            .column("Δ Y and Z", Some("%"));
    }
    for r in hybrid {
        let ours = Some(r.dlf()).filter(|d| d.is_finite());
        let mut row = vec![
            Cell::text(&r.code),
            Cell::num(r.speed_kmh, 0),
            dlf_cell(ours),
            dlf_cell(find(runs, r.x, r.y, 0).map(Run::dlf)),
            dlf_cell(find(runs, r.x, 0, r.z).map(Run::dlf)),
        ];
        if let Some(p) = printed {
            let row_p = p.row(&r.code);
            let diff = ours.zip(row_p).map(|(d, p)| d - p.2);
            row.extend([
                dlf_cell(row_p.map(|p| p.2)),
                dlf_cell(row_p.map(|p| p.3)),
                dlf_cell(row_p.map(|p| p.4)),
                dlf_cell(diff),
            ]);
        }
        t = t.row(row);
    }
    Some(t)
}

/// Table 41: DB 1993 (t = 3, n by geometry level, passenger φ) beside the simulated DLF of
/// the hybrid runs.
pub(super) fn table41(
    study: &ir::Study,
    id: &str,
    runs: &[Run],
) -> Result<Option<Table>, ExecError> {
    let hybrid: Vec<&Run> = runs.iter().filter(|r| r.y > 0 && r.z > 0).collect();
    if hybrid.is_empty() {
        return Ok(None);
    }
    let q = study.base.wheel_load.unwrap_or(105e3);
    let mut t = Table::new(
        format!("{id}_table41"),
        "DB 1993 empirical DLF = t·n·φ (Table 41 layout) beside the simulated one; n per \
         geometry level as Table 41 assigns it",
    )
    .column("XYZ", None)
    .column("V", Some("km/h"))
    .column("t", None)
    .column("n", None)
    .column("φ", None)
    .column("DB 1993 DLF", Some("%"))
    .column("max Q", Some("kN"))
    .column("simulated DLF", Some("%"));
    for r in hybrid {
        let n = TABLE41_N.iter().find(|(y, _)| *y == r.y).map(|(_, n)| *n);
        let res = match n {
            Some(n) => Some(
                db1993(&Db1993 {
                    static_wheel_load_n: q,
                    speed_kmh: r.speed_kmh,
                    t: T_99_7,
                    n,
                    train: TrainType::Passenger,
                })
                .map_err(|e| ExecError::solver(study.span, "Table 41 (DB 1993)", e))?,
            ),
            None => None,
        };
        t = t.row(vec![
            Cell::text(&r.code),
            Cell::num(r.speed_kmh, 0),
            Cell::num(T_99_7, 1),
            n.map_or(Cell::Empty, |n| Cell::num(n, 2)),
            res.map_or(Cell::Empty, |d| Cell::num(d.phi, 3)),
            res.map_or(Cell::Empty, |d| Cell::num(100.0 * d.dlf, 1)),
            res.map_or(Cell::Empty, |d| Cell::num(d.max_wheel_load_n / 1e3, 1)),
            dlf_cell(Some(r.dlf())),
        ]);
    }
    Ok(Some(t))
}
