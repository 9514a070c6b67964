//! The vehicle's assembled system: dofs, mass, stiffness and damping matrices, contact rows,
//! series elements and damper tables.

use super::*;

/// The vehicle's linear structure in matrix form, built once: dof list, diagonal mass,
/// linear stiffness and damping, the compression rows of nonlinear and series elements,
/// contact rows and gravity.
#[derive(Debug, Clone)]
pub struct VehicleSystem {
    /// Generalised coordinates.
    pub dofs: Vec<Dof>,
    /// Diagonal mass matrix (kg or kg·m²).
    pub mass: Vec<f64>,
    /// Linear stiffness of the parallel springs (row-major n×n).
    pub stiffness: Vec<f64>,
    /// Linear damping of the parallel dampers (row-major n×n); tables excluded.
    pub damping: Vec<f64>,
    /// Series spring–damper elements: (compression row, k_m, c, element index).
    pub series: Vec<(Vec<f64>, f64, f64, usize)>,
    /// Table dampers: (compression row, element index).
    pub tables: Vec<(Vec<f64>, usize)>,
    /// Contact rows: wheel displacement w_c = row·q; (row, wheelset body, contact).
    pub contact_rows: Vec<Vec<f64>>,
    /// Gravity load vector (N).
    pub gravity: Vec<f64>,
}

impl VehicleSystem {
    /// Builds the matrices of a validated vehicle.
    pub fn new(vehicle: &Vehicle) -> DynResult<VehicleSystem> {
        vehicle.validate()?;
        let dofs = vehicle.dofs();
        let n = dofs.len();
        let index =
            |body: usize, kind: DofKind| dofs.iter().position(|d| d.body == body && d.kind == kind);
        let point_row = |a: &Attachment| -> Vec<f64> {
            let mut r = vec![0.0; n];
            if let Some(i) = index(a.body, DofKind::Bounce) {
                r[i] += 1.0;
            }
            if let Some(i) = index(a.body, DofKind::Pitch) {
                r[i] += a.dx;
            }
            if let Some(i) = index(a.body, DofKind::Roll) {
                r[i] += a.dy;
            }
            r
        };
        let mut mass = vec![0.0; n];
        let mut gravity = vec![0.0; n];
        for (i, d) in dofs.iter().enumerate() {
            let b = &vehicle.bodies[d.body];
            mass[i] = match d.kind {
                DofKind::Bounce => b.mass,
                DofKind::Pitch => b.pitch_inertia,
                DofKind::Roll => b.roll_inertia,
            };
            if d.kind == DofKind::Bounce {
                gravity[i] = b.mass * GRAVITY;
            }
        }
        let mut stiffness = vec![0.0; n * n];
        let mut damping = vec![0.0; n * n];
        let mut series = Vec::new();
        let mut tables = Vec::new();
        for (ei, e) in vehicle.elements.iter().enumerate() {
            let up = point_row(&e.upper);
            let lo = point_row(&e.lower);
            let a: Vec<f64> = up.iter().zip(&lo).map(|(u, l)| u - l).collect();
            let add = |m: &mut [f64], k: f64| {
                if k != 0.0 {
                    for i in 0..n {
                        for j in 0..n {
                            m[i * n + j] += k * a[i] * a[j];
                        }
                    }
                }
            };
            match &e.law {
                ElementLaw::SeriesSpringDamper {
                    mounting_stiffness,
                    damping: c,
                } => series.push((a.clone(), *mounting_stiffness, *c, ei)),
                ElementLaw::DamperTable { .. } => tables.push((a.clone(), ei)),
                law => {
                    add(&mut stiffness, law.parallel_stiffness());
                    add(&mut damping, law.parallel_damping());
                }
            }
        }
        let mut contact_rows = Vec::new();
        for (bi, b) in vehicle.bodies.iter().enumerate() {
            for c in &b.contacts {
                contact_rows.push(point_row(&Attachment {
                    body: bi,
                    dx: 0.0,
                    dy: c.dy,
                }));
            }
        }
        Ok(VehicleSystem {
            dofs,
            mass,
            stiffness,
            damping,
            series,
            tables,
            contact_rows,
            gravity,
        })
    }

    /// Number of generalised coordinates.
    pub fn n(&self) -> usize {
        self.dofs.len()
    }
}
