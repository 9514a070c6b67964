//! Table 17 statistics of a Benkelman file (n, max, min, mean, sd, CV of the maximum
//! deflection), with the section-4 mat / no-mat split when the data show the stiffness change.

use crate::exec::stiffness::benkelman::Measured;
use crate::exec::stiffness::reference::{Population, Table17Row};
use crate::exec::ExecError;
use crate::report::{Cell, Section, Table};
use dvti_fem::benkelman::{section4, table17_stats, DeflectionData, SeatFilter, Table17Stats};

/// The mat and no-mat zones differ by more than this many sds when the split applies (the
/// section-4 step is about 1.1 mm against sds below 0.1 mm; section 3 stays under 2).
const STEP_IN_SDS: f64 = 3.0;

/// One population of the table.
struct Population17 {
    label: String,
    seats: String,
    stats: Table17Stats,
    printed: Option<Table17Row>,
}

/// The fem crate's section-4 zones for the data's rail: (mat, transition, no mat).
fn zones(data: &DeflectionData) -> (SeatFilter, Vec<i64>, SeatFilter, &'static str) {
    if data.first_seat.rem_euclid(2) == 1 {
        (
            section4::field_mat(),
            section4::FIELD_TRANSITION.to_vec(),
            section4::field_no_mat(),
            "1–13",
        )
    } else {
        (
            section4::inside_mat(),
            section4::INSIDE_TRANSITION.to_vec(),
            section4::inside_no_mat(),
            "2–14",
        )
    }
}

/// Mat / no-mat statistics when the data show the sub-ballast-mat step in those zones.
fn split(data: &DeflectionData) -> Option<(Table17Stats, Table17Stats, Vec<i64>, String, String)> {
    let (mat, transition, no_mat, mat_seats) = zones(data);
    let (m, n) = (
        table17_stats(data, &mat).ok()?,
        table17_stats(data, &no_mat).ok()?,
    );
    let step = (m.mean - n.mean).abs();
    (step > STEP_IN_SDS * m.sd.max(n.sd)).then(|| {
        let no_mat_seats = format!("{}–{}", no_mat.min.unwrap_or(0), no_mat.max.unwrap_or(0));
        (m, n, transition, mat_seats.to_string(), no_mat_seats)
    })
}

/// The data at each wheel load level (a file may hold several).
fn per_load(m: &Measured) -> Vec<(f64, DeflectionData)> {
    let loads = m.wheel_loads();
    if loads.len() <= 1 {
        return vec![(loads.first().copied().unwrap_or(f64::NAN), m.data.clone())];
    }
    loads
        .into_iter()
        .filter_map(|q| {
            let points = m
                .data
                .points
                .iter()
                .filter(|p| p.wheel_load == q)
                .copied()
                .collect();
            DeflectionData::new(points, m.data.spacing)
                .ok()
                .map(|d| (q, d))
        })
        .collect()
}

fn stats_cells(s: &Table17Stats) -> Vec<Cell> {
    vec![
        Cell::num(s.n as f64, 0),
        Cell::num(s.max * 1e3, 2),
        Cell::num(s.min * 1e3, 2),
        Cell::num(s.mean * 1e3, 2),
        Cell::num(s.sd * 1e3, 2),
        Cell::num(s.cv_percent, 1),
    ]
}

/// The Table 17 section for one file.
pub fn table17_section(id: &str, m: &Measured) -> Result<Section, ExecError> {
    let mut t = Table::new(
        format!("{id}_table17"),
        format!(
            "Statistics of the maximum rail deflection, {} (layout of Table 17)",
            m.name
        ),
    )
    .column("population", None)
    .column("seats", None)
    .column("wheel load", Some("kN"))
    .column("values", None)
    .column("n", None)
    .column("max", Some("mm"))
    .column("min", Some("mm"))
    .column("mean", Some("mm"))
    .column("sd", Some("mm"))
    .column("CV", Some("%"));
    let mut section = Section::new(format!("Benkelman statistics: {}", m.name));
    for (q, data) in per_load(m) {
        let Ok(all) = table17_stats(&data, &SeatFilter::all()) else {
            section = section.paragraph(format!(
                "At {} kN the file has fewer than 2 maximum (offset 0) readings: no statistics.",
                crate::format::trimmed(q / 1e3, 3)
            ));
            continue;
        };
        let load = Some(q);
        let printed = m.reference();
        let mut pops = vec![Population17 {
            label: "all seats".into(),
            seats: format!("{}–{}", data.first_seat, data.last_seat),
            stats: all,
            printed: printed.and_then(|r| r.table17(load, Population::All)),
        }];
        if let Some((mat, no_mat, transition, mat_seats, no_mat_seats)) = split(&data) {
            pops.push(Population17 {
                label: "without sub-ballast mat".into(),
                seats: no_mat_seats.clone(),
                stats: no_mat,
                printed: printed.and_then(|r| r.table17(load, Population::NoMat)),
            });
            pops.push(Population17 {
                label: "with sub-ballast mat".into(),
                seats: mat_seats.clone(),
                stats: mat,
                printed: printed.and_then(|r| r.table17(load, Population::Mat)),
            });
            let t: Vec<String> = transition.iter().map(i64::to_string).collect();
            section = section.paragraph(format!(
                "The maximum deflections step at the sub-ballast mat, so the file is split as \
                 the FEM crate's section-4 zones: with mat seats {mat_seats}, without mat seats \
                 {no_mat_seats}, transition seats {} left out of both. The dissertation does not \
                 say which seats it left out; its n (43 + 7 field side, 23 + 7 inside) count the \
                 zones with the transition seats, so n differs.",
                t.join(", ")
            ));
        }
        for p in pops {
            let head = |values: &str| {
                vec![
                    Cell::text(p.label.clone()),
                    Cell::text(p.seats.clone()),
                    Cell::num(q / 1e3, 0),
                    Cell::text(values),
                ]
            };
            let mut row = head("computed");
            row.extend(stats_cells(&p.stats));
            t = t.row(row);
            if let Some((n, max, min, mean, sd, cv)) = p.printed {
                let mut row = head("dissertation (printed)");
                row.extend([
                    Cell::num(n as f64, 0),
                    Cell::num(max, 2),
                    Cell::num(min, 2),
                    Cell::num(mean, 2),
                    Cell::num(sd, 2),
                    Cell::num(cv, 1),
                ]);
                t = t.row(row);
                let s = &p.stats;
                let mut row = head("difference");
                row.extend([
                    Cell::num(s.n as f64 - n as f64, 0),
                    Cell::num(s.max * 1e3 - max, 3),
                    Cell::num(s.min * 1e3 - min, 3),
                    Cell::num(s.mean * 1e3 - mean, 3),
                    Cell::num(s.sd * 1e3 - sd, 3),
                    Cell::num(s.cv_percent - cv, 2),
                ]);
                t = t.row(row);
            }
        }
    }
    let section = section.paragraph(
        "Maximum deflection = the offset-0 reading of each loaded seat; sd is the sample sd \
         (n − 1), CV = sd/mean. Printed values: dissertation Table 17, shown for its files \
         at its wheel loads.",
    );
    let section = if m.reference().is_none() {
        section.paragraph(
            "This measurement declares no printed values to compare with (`reference = \
             thesis.…` in its `benkelman(…)`), so none are shown.",
        )
    } else {
        section
    };
    Ok(section.table(t))
}
