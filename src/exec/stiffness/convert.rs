//! IR track → FEM structs: rail, mesh, the seat's layer chain, seat positions with boundary
//! seats, and the calibration setup.

use super::benkelman::Measured;
use crate::exec::ExecError;
use crate::ir::{self, Spacing};
use dvti_fem::calibrate::SectionSeats;
use dvti_fem::{
    BeamTheory, CalibrationSetup, Mesh, Rail, SeatSupport, SpringDamper, Track, B70_HALF_AREA,
    BALLAST_THICKNESS,
};

/// Free rail beyond the end seats when a track declares no `overhang`, m: none, since the
/// boundary seats already keep the rail ends away from the section.
pub const DEFAULT_OVERHANG: f64 = 0.0;

/// Relative tolerance for "all bays equal" (bays are written in mm, so 1e-9 is exact).
const EQUAL_BAYS: f64 = 1e-9;

/// The FEM rail of an IR rail (same SI values).
pub fn fem_rail(r: &ir::Rail) -> Rail {
    Rail {
        youngs_modulus: r.youngs_modulus,
        second_moment: r.second_moment,
        mass_per_length: r.mass_per_length,
        area: r.area,
        shear_modulus: r.shear_modulus,
        shear_coefficient: r.shear_coefficient,
    }
}

/// The FEM mesh of an IR mesh.
pub fn fem_mesh(m: &ir::Mesh) -> Mesh {
    Mesh {
        elements_per_bay: m.elements_per_bay,
        theory: match m.theory {
            ir::BeamTheory::EulerBernoulli => BeamTheory::EulerBernoulli,
            ir::BeamTheory::Timoshenko => BeamTheory::Timoshenko,
        },
    }
}

fn spring(l: &ir::SpringLayer) -> SpringDamper {
    SpringDamper {
        stiffness: l.stiffness,
        damping: l.damping,
    }
}

/// The declared seat: pad → sleeper mass → under sleeper pad → ballast (spring, damper, mass)
/// → sub-ballast mat → subgrade.
pub fn seat_template(t: &ir::Track) -> SeatSupport {
    SeatSupport {
        pad: spring(&t.pad),
        sleeper_mass: t.sleeper.mass,
        under_sleeper_pad: t.under_sleeper_pad.as_ref().map(spring),
        ballast: SpringDamper {
            stiffness: t.ballast.stiffness,
            damping: t.ballast.damping,
        },
        ballast_mass: t.ballast.mass,
        sub_ballast_mat: t.sub_ballast_mat.as_ref().map(spring),
        subgrade: t.subgrade.as_ref().map(spring),
    }
}

/// x of the section's seats (first at 0) for `n` seats; per-bay spacing must list n − 1 bays.
pub fn core_positions(t: &ir::Track, n: usize) -> Result<Vec<f64>, ExecError> {
    match &t.spacing {
        Spacing::Uniform(a) => Ok((0..n).map(|i| i as f64 * a).collect()),
        Spacing::Bays(bays) => {
            if bays.len() + 1 != n {
                return Err(ExecError::field(
                    t.span_of("spacing"),
                    "seat_count",
                    format!(
                        "track `{}` lists {} bays ({} seats) but its section has {n} seats",
                        t.name,
                        bays.len(),
                        bays.len() + 1
                    ),
                    "give one bay length per gap between neighbouring seats",
                ));
            }
            let mut x = Vec::with_capacity(n);
            let mut at = 0.0;
            x.push(at);
            for b in bays {
                at += b;
                x.push(at);
            }
            Ok(x)
        }
    }
}

/// The section's positions extended by `nb` seats at each end, at the end bays' lengths.
pub fn with_boundary(core: &[f64], nb: usize) -> Vec<f64> {
    let (first, last) = match (core.first(), core.last()) {
        (Some(f), Some(l)) => (*f, *l),
        _ => return core.to_vec(),
    };
    let bay = |i: usize, j: usize| match (core.get(i), core.get(j)) {
        (Some(a), Some(b)) => (b - a).abs(),
        _ => 0.0,
    };
    let (left_bay, right_bay) = (bay(0, 1), bay(core.len().saturating_sub(2), core.len() - 1));
    let mut x: Vec<f64> = (0..nb)
        .rev()
        .map(|i| first - (i + 1) as f64 * left_bay)
        .collect();
    x.extend_from_slice(core);
    x.extend((0..nb).map(|i| last + (i + 1) as f64 * right_bay));
    x
}

/// A FEM track from positions and supports, validated (errors name the seat index).
pub fn fem_track(
    t: &ir::Track,
    seat_x: Vec<f64>,
    supports: Vec<SeatSupport>,
) -> Result<Track, ExecError> {
    let track = Track {
        rail: fem_rail(&t.rail),
        seat_x,
        supports,
        overhang: t.overhang.unwrap_or(DEFAULT_OVERHANG),
    };
    track.validate().map_err(|e| {
        crate::exec::fields::fem_error(t, e, t.span, &format!("track `{}`", t.name))
    })?;
    Ok(track)
}

/// Every seat as declared: `seats` section seats plus the boundary seats.
pub fn uniform_track(t: &ir::Track) -> Result<Track, ExecError> {
    let n = match (&t.spacing, t.seats) {
        (_, Some(n)) => n,
        (Spacing::Bays(b), None) => b.len() + 1,
        (Spacing::Uniform(_), None) => {
            return Err(ExecError::at(
                t.span,
                "seat_count",
                format!(
                    "track `{}` declares neither `seats` nor a stiffness source, so its number \
                     of seats is unknown",
                    t.name
                ),
                "declare `seats = 75` (or a `stiffness = benkelman(…)`/`stand_in(…)` source)",
            ))
        }
    };
    let x = with_boundary(&core_positions(t, n)?, t.boundary_seats);
    let supports = vec![seat_template(t); x.len()];
    fem_track(t, x, supports)
}

/// The one spacing a calibration model needs (the FEM calibrators assume uniform bays).
pub fn uniform_spacing(t: &ir::Track) -> Result<f64, ExecError> {
    match &t.spacing {
        Spacing::Uniform(a) => Ok(*a),
        Spacing::Bays(b) => {
            let first = b.first().copied().unwrap_or(f64::NAN);
            if b.iter()
                .all(|x| (x - first).abs() <= EQUAL_BAYS * first.abs())
                && first > 0.0
            {
                Ok(first)
            } else {
                Err(ExecError::field(
                    t.span_of("spacing"),
                    "calibration_spacing",
                    format!(
                        "track `{}` has unequal bays, but calibration against Benkelman \
                         deflection lines needs one seat spacing",
                        t.name
                    ),
                    "declare `spacing = 600 mm` for a calibrated track",
                ))
            }
        }
    }
}

/// The calibration model of a track: its rail, seat template, boundary seats, mesh and the
/// section's seat numbers (from the declared seat count, starting at the file's first seat).
pub fn calibration_setup(t: &ir::Track, m: &Measured) -> Result<CalibrationSetup, ExecError> {
    let template = seat_template(t);
    // Implied modulus E = k·h/A of the calibrated layer: the declared ballast geometry, else
    // the dissertation's (30 cm under a B70 half sleeper).
    let area = t.ballast.area.or(t.sleeper.area).unwrap_or(B70_HALF_AREA);
    let thickness = t.ballast.thickness.unwrap_or(BALLAST_THICKNESS);
    Ok(CalibrationSetup {
        rail: fem_rail(&t.rail),
        template,
        layer: super::calibrated_layer(&t.calibration),
        n_boundary: t.boundary_seats,
        mesh: fem_mesh(&t.mesh),
        layer_area: area,
        layer_thickness: thickness,
        section: m.section,
        ..CalibrationSetup::default()
    })
}

/// Static stiffness of a seat whose ballast spring is `k` (N/m): every layer in series.
pub fn seat_total(template: &SeatSupport, k: f64) -> f64 {
    let mut s = *template;
    s.ballast.stiffness = k;
    s.total_stiffness()
}

/// The section seats (from [`SectionSeats`]) as a count.
pub fn section_len(s: &SectionSeats) -> usize {
    ((s.last - s.first) / 2) as usize + 1
}
