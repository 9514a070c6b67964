//! Rigid-body eigenmodes of the vehicle on rigid track (the dissertation's Table 33).
//!
//! *Undamped*: K·φ = ω²·M·φ with every damper removed. A series spring–damper (the secondary
//! damper with its mounting stiffness) then transmits no force, because its spring is in
//! series with a damper of zero force; it is therefore absent from the undamped problem.
//!
//! *Damped*: the first-order state-space form ẋ = A·x with x = [q, q̇, d] (d the damper
//! strokes of the series elements, massless internal states), solved as a general real
//! eigenproblem (faer `Mat::eigen`). A complex pair λ = −ζω ± iω√(1−ζ²) gives the natural
//! frequency f = |λ|/2π and damping ratio ζ = −Re λ/|λ|; real eigenvalues are relaxation
//! modes (reported as time constants). Table dampers enter with their slope at zero velocity.
//!
//! Rigid track: either the wheelsets are held fixed ([`ModalSupport::FixedWheelsets`]) or
//! they sit on the Hertz contact linearised at the static wheel load
//! ([`ModalSupport::LinearisedHertz`]).

use crate::contact::{Hertz, WheelProfile};
use crate::error::{DynError, DynResult};
use crate::vehicle::{BodyKind, DofKind, Vehicle, VehicleSystem, GRAVITY};
use faer::{Mat, Side};
use serde::{Deserialize, Serialize};

/// How the wheelsets are supported for the modal analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum ModalSupport {
    /// Wheelset dofs removed (held fixed on rigid rails).
    #[default]
    FixedWheelsets,
    /// Wheelsets on the Hertz springs linearised at the static load of each wheel
    /// (static loads from the vehicle statics on rigid rails).
    LinearisedHertz(WheelProfile),
}

/// Parameters of [`vehicle_modes`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct ModesParams {
    /// Wheelset support. Default: fixed wheelsets.
    pub support: ModalSupport,
}

impl ModesParams {
    /// Nothing to check beyond the type; kept for the uniform solver interface.
    pub fn validate(&self) -> DynResult<()> {
        Ok(())
    }
}

/// One undamped mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UndampedMode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// "car body bounce", "bogie 1 pitch", ...: the dof with the largest kinetic-energy share.
    pub label: String,
    /// Body of the dominant dof.
    pub body: String,
    /// Kind of the dominant dof.
    pub kind: DofKind,
    /// Kinetic-energy share of the dominant dof (0–1).
    pub share: f64,
    /// Mode shape over the free dofs (mass-normalised), in [`VehicleModes::dofs`] order.
    pub shape: Vec<f64>,
}

/// One damped (complex) mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DampedMode {
    /// Natural frequency |λ|/2π (Hz), what multibody tools list as the eigenfrequency.
    pub frequency_hz: f64,
    /// Damped frequency Im λ/2π (Hz).
    pub damped_frequency_hz: f64,
    /// Damping ratio ζ = −Re λ/|λ|.
    pub damping_ratio: f64,
    /// Label of the dominant dof (by |displacement|²·mass).
    pub label: String,
    /// Body of the dominant dof.
    pub body: String,
    /// Kind of the dominant dof.
    pub kind: DofKind,
    /// Share of the dominant dof (0–1).
    pub share: f64,
}

/// Result of [`vehicle_modes`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleModes {
    /// Support used.
    pub support: ModalSupport,
    /// Free dofs: (body name, kind).
    pub dofs: Vec<(String, DofKind)>,
    /// Undamped modes, ascending frequency.
    pub undamped: Vec<UndampedMode>,
    /// Damped oscillatory modes, ascending frequency.
    pub damped: Vec<DampedMode>,
    /// Time constants of the real (relaxation) eigenvalues (s), ascending.
    pub relaxation_times: Vec<f64>,
}

/// Size counters of [`vehicle_modes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct ModesStats {
    /// Free second-order dofs.
    pub free_dofs: usize,
    /// Size of the first-order state matrix.
    pub state_size: usize,
}

/// Static wheel loads on rigid rails (N), in [`Vehicle::contacts`] order: solves the linear
/// statics with the wheels held at zero displacement and reads the reactions.
pub fn static_wheel_loads_rigid(vehicle: &Vehicle) -> DynResult<Vec<f64>> {
    let sys = VehicleSystem::new(vehicle)?;
    let n = sys.n();
    // Wheelset dofs are fixed; solve K_ff q_f = g_f, reactions R = g − K q on fixed dofs are
    // shared between the wheelset's contacts by the contact rows (equal split without roll).
    let free: Vec<usize> = (0..n)
        .filter(|&i| vehicle.bodies[sys.dofs[i].body].kind == BodyKind::Rigid)
        .collect();
    let q = solve_dense_subset(&sys.stiffness, n, &free, &sys.gravity, "vehicle statics")?;
    // Generalised reaction on each wheelset dof.
    let mut reaction = sys.gravity.clone();
    for (i, r) in reaction.iter_mut().enumerate() {
        for j in 0..n {
            *r -= sys.stiffness[i * n + j] * q[j];
        }
    }
    let contacts = vehicle.contacts();
    let mut loads = vec![0.0; contacts.len()];
    // For each wheelset, solve for contact forces P with Σ_c row_c P_c = reaction on its dofs.
    for (bi, b) in vehicle.bodies.iter().enumerate() {
        if b.kind != BodyKind::Wheelset {
            continue;
        }
        let idx: Vec<usize> = contacts
            .iter()
            .enumerate()
            .filter(|(_, (w, _))| *w == bi)
            .map(|(i, _)| i)
            .collect();
        let bounce = sys
            .dofs
            .iter()
            .position(|d| d.body == bi && d.kind == DofKind::Bounce)
            .unwrap_or(0);
        let roll = sys
            .dofs
            .iter()
            .position(|d| d.body == bi && d.kind == DofKind::Roll);
        match (roll, idx.len()) {
            (Some(r), 2) => {
                // Two contacts, bounce and roll equations: P1 + P2 = R_z, dy1 P1 + dy2 P2 = R_φ.
                let (c1, c2) = (contacts[idx[0]].1, contacts[idx[1]].1);
                let det = c2.dy - c1.dy;
                if det.abs() < 1e-12 {
                    return Err(DynError::Body {
                        body: b.name.clone(),
                        what: "two contacts at the same dy cannot carry roll".into(),
                    });
                }
                loads[idx[1]] = (reaction[r] - c1.dy * reaction[bounce]) / det;
                loads[idx[0]] = reaction[bounce] - loads[idx[1]];
            }
            _ => {
                for &i in &idx {
                    loads[i] = reaction[bounce] / idx.len() as f64;
                }
            }
        }
    }
    Ok(loads)
}

/// Solves the dense symmetric subsystem A[s,s]·x_s = b[s] (x = 0 elsewhere).
fn solve_dense_subset(
    a: &[f64],
    n: usize,
    subset: &[usize],
    b: &[f64],
    stage: &'static str,
) -> DynResult<Vec<f64>> {
    let m = subset.len();
    let mut x = vec![0.0; n];
    if m == 0 {
        return Ok(x);
    }
    let am = Mat::<f64>::from_fn(m, m, |i, j| a[subset[i] * n + subset[j]]);
    let llt = am.llt(Side::Lower).map_err(|e| DynError::LinearAlgebra {
        stage,
        what: format!(
            "{e:?}: the suspension stiffness is singular (a body without vertical or pitch support?)"
        ),
    })?;
    let mut rhs = Mat::<f64>::from_fn(m, 1, |i, _| b[subset[i]]);
    use faer::linalg::solvers::Solve;
    llt.solve_in_place(rhs.as_mut());
    for (k, &i) in subset.iter().enumerate() {
        x[i] = rhs[(k, 0)];
    }
    Ok(x)
}

/// The dominant dof of a shape by energy weights w_i (returns index and share).
fn dominant(weights: &[f64]) -> (usize, f64) {
    let total: f64 = weights.iter().sum();
    let (i, w) =
        weights.iter().enumerate().fold(
            (0, f64::MIN),
            |acc, (i, &w)| if w > acc.1 { (i, w) } else { acc },
        );
    (i, if total > 0.0 { w / total } else { 0.0 })
}

/// Undamped and damped eigenmodes of the vehicle on rigid track.
pub fn vehicle_modes(
    vehicle: &Vehicle,
    params: &ModesParams,
) -> DynResult<(VehicleModes, ModesStats)> {
    params.validate()?;
    let sys = VehicleSystem::new(vehicle)?;
    let n = sys.n();
    let (k, free) = supported_stiffness(vehicle, &sys, params.support)?;
    let nf = free.len();
    if nf == 0 {
        return Err(DynError::Vehicle(
            "no free dofs for the modal analysis".into(),
        ));
    }
    let dof_names: Vec<(String, DofKind)> = free
        .iter()
        .map(|&i| {
            (
                vehicle.bodies[sys.dofs[i].body].name.clone(),
                sys.dofs[i].kind,
            )
        })
        .collect();
    let mass: Vec<f64> = free.iter().map(|&i| sys.mass[i]).collect();
    let undamped = undamped_modes(&k, n, &free, &mass, &dof_names)?;
    let am = damped_state_matrix(vehicle, &sys, &k, &free, &mass);
    let size = am.nrows();
    let (damped, relaxation_times) = damped_modes(am, &mass, &dof_names)?;
    Ok((
        VehicleModes {
            support: params.support,
            dofs: dof_names,
            undamped,
            damped,
            relaxation_times,
        },
        ModesStats {
            free_dofs: nf,
            state_size: size,
        },
    ))
}

/// The stiffness matrix (n×n, row-major) of the vehicle on its support and the free dofs:
/// with fixed wheelsets the wheelset dofs are removed; on linearised Hertz every dof is free
/// and each wheel adds its contact spring at its static load.
fn supported_stiffness(
    vehicle: &Vehicle,
    sys: &VehicleSystem,
    support: ModalSupport,
) -> DynResult<(Vec<f64>, Vec<usize>)> {
    let n = sys.n();
    let mut k = sys.stiffness.clone();
    let is_wheelset = |i: usize| vehicle.bodies[sys.dofs[i].body].kind == BodyKind::Wheelset;
    let free: Vec<usize> = match support {
        ModalSupport::FixedWheelsets => (0..n).filter(|&i| !is_wheelset(i)).collect(),
        ModalSupport::LinearisedHertz(profile) => {
            add_hertz_springs(vehicle, sys, profile, &mut k)?;
            (0..n).collect()
        }
    };
    Ok((k, free))
}

/// Adds to `k` the Hertz spring of every wheel, linearised at its static load on rigid rails
/// (kh·rowᵀ·row over the contact's row); a wheel without load cannot be linearised.
fn add_hertz_springs(
    vehicle: &Vehicle,
    sys: &VehicleSystem,
    profile: WheelProfile,
    k: &mut [f64],
) -> DynResult<()> {
    let n = sys.n();
    let loads = static_wheel_loads_rigid(vehicle)?;
    for ((row, (_, c)), p0) in sys.contact_rows.iter().zip(vehicle.contacts()).zip(&loads) {
        if *p0 <= 0.0 {
            return Err(DynError::Vehicle(format!(
                "wheel '{}' carries no static load ({p0:.1} N); cannot linearise Hertz",
                c.name
            )));
        }
        let kh = Hertz::new(c.wheel_radius, profile)?.linear_stiffness(*p0);
        for i in 0..n {
            for j in 0..n {
                k[i * n + j] += kh * row[i] * row[j];
            }
        }
    }
    Ok(())
}

/// "car body bounce", "bogie 1 pitch", ...: the label of free dof `d`.
fn dof_label(dof_names: &[(String, DofKind)], d: usize) -> String {
    format!("{} {}", dof_names[d].0, dof_names[d].1.word())
}

/// The undamped modes over the free dofs, in the eigensolver's (ascending) order, from the
/// symmetric A = M^{-1/2} K M^{-1/2}; a non-positive eigenvalue means a free rigid-body
/// motion and is an error.
fn undamped_modes(
    k: &[f64],
    n: usize,
    free: &[usize],
    mass: &[f64],
    dof_names: &[(String, DofKind)],
) -> DynResult<Vec<UndampedMode>> {
    let nf = free.len();
    let s: Vec<f64> = mass.iter().map(|m| 1.0 / m.sqrt()).collect();
    let a = Mat::<f64>::from_fn(nf, nf, |i, j| k[free[i] * n + free[j]] * s[i] * s[j]);
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| DynError::LinearAlgebra {
            stage: "vehicle undamped eigenproblem",
            what: format!("{e:?}"),
        })?;
    let mut undamped = Vec::with_capacity(nf);
    for j in 0..nf {
        let w2 = evd.S().column_vector()[j];
        if !(w2.is_finite() && w2 > 0.0) {
            return Err(DynError::Vehicle(format!(
                "undamped eigenvalue {j} is {w2:.3e}: the suspension leaves a free rigid-body motion"
            )));
        }
        let shape: Vec<f64> = (0..nf).map(|i| evd.U()[(i, j)] * s[i]).collect();
        let weights: Vec<f64> = (0..nf).map(|i| mass[i] * shape[i] * shape[i]).collect();
        let (d, share) = dominant(&weights);
        undamped.push(UndampedMode {
            frequency_hz: w2.sqrt() / (2.0 * std::f64::consts::PI),
            label: dof_label(dof_names, d),
            body: dof_names[d].0.clone(),
            kind: dof_names[d].1,
            share,
            shape,
        });
    }
    Ok(undamped)
}

/// The first-order state matrix A of x = [q, q̇, d] over the free dofs (size 2·nf + series
/// elements): viscous dampers and table dampers (slope at zero velocity) act on q̇, each series
/// spring–damper adds its stroke d as a massless internal state.
fn damped_state_matrix(
    vehicle: &Vehicle,
    sys: &VehicleSystem,
    k: &[f64],
    free: &[usize],
    mass: &[f64],
) -> Mat<f64> {
    let n = sys.n();
    let nf = free.len();
    let ns = sys.series.len();
    let size = 2 * nf + ns;
    let mut am = Mat::<f64>::zeros(size, size);
    for i in 0..nf {
        am[(i, nf + i)] = 1.0;
        for j in 0..nf {
            am[(nf + i, j)] = -k[free[i] * n + free[j]] / mass[i];
            am[(nf + i, nf + j)] = -sys.damping[free[i] * n + free[j]] / mass[i];
        }
    }
    for (row, ei) in &sys.tables {
        let c0 = vehicle.elements[*ei].law.parallel_damping();
        for i in 0..nf {
            for j in 0..nf {
                am[(nf + i, nf + j)] -= c0 * row[free[i]] * row[free[j]] / mass[i];
            }
        }
    }
    for (si, (row, km, c, _)) in sys.series.iter().enumerate() {
        let d = 2 * nf + si;
        for i in 0..nf {
            let ai = row[free[i]];
            for j in 0..nf {
                am[(nf + i, j)] -= km * ai * row[free[j]] / mass[i];
            }
            am[(nf + i, d)] += km * ai / mass[i];
            am[(d, i)] = km / c * ai;
        }
        am[(d, d)] = -km / c;
    }
    am
}

/// The eigenvalues of the state matrix `am`: the oscillatory modes (one per complex pair, the
/// Im λ > 0 member) ascending in natural frequency, and the time constants of the decaying
/// real eigenvalues, ascending. A non-finite eigenvalue is an error.
fn damped_modes(
    am: Mat<f64>,
    mass: &[f64],
    dof_names: &[(String, DofKind)],
) -> DynResult<(Vec<DampedMode>, Vec<f64>)> {
    let nf = mass.len();
    let size = am.nrows();
    let eig = am.eigen().map_err(|e| DynError::LinearAlgebra {
        stage: "vehicle damped eigenproblem",
        what: format!("{e:?}"),
    })?;
    let mut damped = Vec::new();
    let mut relaxation_times = Vec::new();
    for j in 0..size {
        let lam = eig.S().column_vector()[j];
        let modulus = (lam.re * lam.re + lam.im * lam.im).sqrt();
        if !modulus.is_finite() {
            return Err(DynError::NonFinite {
                stage: "vehicle damped eigenproblem",
                what: format!("eigenvalue {j}"),
            });
        }
        if lam.im.abs() <= 1e-9 * modulus.max(1e-300) {
            if lam.re < 0.0 {
                relaxation_times.push(-1.0 / lam.re);
            }
            continue;
        }
        if lam.im < 0.0 {
            continue;
        }
        let weights: Vec<f64> = (0..nf)
            .map(|i| {
                let u = eig.U()[(i, j)];
                mass[i] * (u.re * u.re + u.im * u.im)
            })
            .collect();
        let (d, share) = dominant(&weights);
        damped.push(DampedMode {
            frequency_hz: modulus / (2.0 * std::f64::consts::PI),
            damped_frequency_hz: lam.im / (2.0 * std::f64::consts::PI),
            damping_ratio: -lam.re / modulus,
            label: dof_label(dof_names, d),
            body: dof_names[d].0.clone(),
            kind: dof_names[d].1,
            share,
        });
    }
    damped.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    relaxation_times.sort_by(f64::total_cmp);
    Ok((damped, relaxation_times))
}

/// The weight on each wheel under gravity if the vehicle were statically determinate and
/// symmetric: total weight / number of wheels (N). A quick reference for tests and reports.
pub fn mean_wheel_load(vehicle: &Vehicle) -> f64 {
    let wheels = vehicle.contacts().len().max(1);
    vehicle.total_mass() * GRAVITY / wheels as f64
}
