//! Time stepping of one rail's track under moving contact forces, behind one interface used
//! by the co-simulation: rigid rail (Model 2), modal track (Models 3/4) and the full FEM track
//! integrated directly without condensation.
//!
//! All three use the Newmark scheme of the co-simulation (average acceleration by default).
//! Within a step the contact forces P at the end of the step are unknown; each model returns
//! the "free" rail deflection at the contacts (P = 0) and the step compliance G (m/N) so that
//! w = w_free + G·P, which the contact Newton iteration uses; `commit` then advances the
//! state with the converged P. The track's own weight is not applied: deflections are
//! measured from the track's self-weight equilibrium.

use crate::error::{non_negative, param, positive, DynError, DynResult};
use crate::modal_track::ModalTrack;
use crate::moving_load::CriticalSpeed;
use crate::sparse::{cholesky, BandedFlex, Csc, RailGeometry, RailPoint};
use dvti_fem::Assembled;
use faer::sparse::linalg::solvers::Llt;
use serde::Serialize;

/// Newmark constants for one step size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Newmark {
    pub h: f64,
    pub beta: f64,
    pub gamma: f64,
    /// 1/(β·h²)
    pub a0: f64,
    /// γ/(β·h)
    pub a1: f64,
}

impl Newmark {
    pub fn new(h: f64, beta: f64, gamma: f64) -> Newmark {
        Newmark {
            h,
            beta,
            gamma,
            a0: 1.0 / (beta * h * h),
            a1: gamma / (beta * h),
        }
    }

    /// Predictors û = u + h·v + h²(½ − β)·a and ṽ = v + h(1 − γ)·a.
    #[inline]
    pub fn predict(&self, u: f64, v: f64, a: f64) -> (f64, f64) {
        (
            u + self.h * v + self.h * self.h * (0.5 - self.beta) * a,
            v + self.h * (1.0 - self.gamma) * a,
        )
    }

    /// Acceleration and velocity at the end of the step from u₁ and the predictors.
    #[inline]
    pub fn correct(&self, u1: f64, u_hat: f64, v_tilde: f64) -> (f64, f64) {
        let a1 = self.a0 * (u1 - u_hat);
        (a1, v_tilde + self.gamma * self.h * a1)
    }
}

/// Damping of the full FEM track integrated directly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum FemDamping {
    /// The layer dampers of the assembly (C of `dvti-fem`).
    Layers,
    /// Rayleigh damping α·M + β·K (α in 1/s, β in s); identical to the modal track with
    /// [`crate::ModalTrackParams::rayleigh`] set to the same pair.
    Rayleigh(f64, f64),
    /// None.
    None,
}

/// Parameters of the full-FEM track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FemTrackParams {
    /// Damping model. Default: the layer dampers.
    pub damping: FemDamping,
    /// Distance (m) up to which rail compliances are stored; `None` = automatic (see
    /// [`crate::ModalTrackParams::flexibility_band`]).
    pub flexibility_band: Option<f64>,
}

impl Default for FemTrackParams {
    fn default() -> Self {
        FemTrackParams {
            damping: FemDamping::Layers,
            flexibility_band: None,
        }
    }
}

impl FemTrackParams {
    /// Checks the values.
    pub fn validate(&self) -> DynResult<()> {
        if let Some(b) = self.flexibility_band {
            if !positive(b) {
                return Err(param(
                    "flexibility_band",
                    format!("{b} m must be finite and > 0"),
                ));
            }
        }
        if let FemDamping::Rayleigh(a, b) = self.damping {
            if !(non_negative(a) && non_negative(b)) {
                return Err(param(
                    "rayleigh",
                    format!("({a}, {b}) must be finite and >= 0"),
                ));
            }
        }
        Ok(())
    }
}

/// The full FEM track of one rail, integrated without condensation.
#[derive(Debug, Clone)]
pub struct FemTrack {
    /// The assembly (K, M, C, dof map).
    pub assembled: Assembled,
    /// Parameters.
    pub params: FemTrackParams,
    /// Flexibility band in use (m).
    pub band: f64,
}

impl FemTrack {
    /// Wraps an assembly after checking the parameters.
    pub fn new(assembled: Assembled, params: FemTrackParams) -> DynResult<FemTrack> {
        params.validate()?;
        let band = params.flexibility_band.unwrap_or_else(|| {
            crate::modal_track::auto_band(CriticalSpeed::from_assembled(&assembled).ok().as_ref())
        });
        Ok(FemTrack {
            assembled,
            params,
            band,
        })
    }
}

/// The track model of one rail.
// A handful of long-lived values: boxing the large variants buys nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum TrackModel {
    /// Rigid rail: no deflection (Model 2).
    Rigid,
    /// Modal track (Models 3 and 4).
    Modal(ModalTrack),
    /// Full FEM track, direct integration.
    Fem(FemTrack),
}

impl TrackModel {
    /// Rail extent in track coordinates (None for a rigid rail: unbounded).
    pub fn rail_range(&self) -> Option<(f64, f64)> {
        match self {
            TrackModel::Rigid => None,
            TrackModel::Modal(m) => Some(m.rail_range()),
            TrackModel::Fem(f) => {
                let x = &f.assembled.dofs.node_x;
                Some((x.first().copied()?, x.last().copied()?))
            }
        }
    }

    /// Short name for outputs.
    pub fn kind(&self) -> &'static str {
        match self {
            TrackModel::Rigid => "rigid",
            TrackModel::Modal(_) => "modal",
            TrackModel::Fem(_) => "fem",
        }
    }
}

/// Time-stepping state of one rail.
#[allow(clippy::large_enum_variant)]
pub(crate) enum RailState<'a> {
    Rigid,
    Modal(ModalState<'a>),
    Fem(Box<FemState<'a>>),
}

pub(crate) struct ModalState<'a> {
    track: &'a ModalTrack,
    zeta: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// Per-mode step compliance g_j and free response (set in predict).
    g: Vec<f64>,
    b: Vec<f64>,
    /// g_j·b_j; g_j − 1/ω_j² (the step compliance with the static part moved to the
    /// residual); modal damping 2ζω; φ_c ∘ g per contact (work).
    gb: Vec<f64>,
    g_res: Vec<f64>,
    c: Vec<f64>,
    u: Vec<Vec<f64>>,
    u_hat: Vec<f64>,
    v_tilde: Vec<f64>,
    nm: Option<Newmark>,
    /// Contacts of the current step: location, mode values, x.
    points: Vec<(RailPoint, f64)>,
    phi: Vec<Vec<f64>>,
    /// Last committed forces (for the residual part of output deflections).
    p_last: Vec<f64>,
}

pub(crate) struct FemState<'a> {
    track: &'a FemTrack,
    rail: RailGeometry,
    k: Csc,
    m: Csc,
    c: Option<Csc>,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    u_free: Vec<f64>,
    u_hat: Vec<f64>,
    v_tilde: Vec<f64>,
    eff: Option<(Llt<usize, f64>, BandedFlex)>,
    stat: Option<(Llt<usize, f64>, BandedFlex)>,
    nm: Option<Newmark>,
    points: Vec<(RailPoint, f64)>,
    work: Vec<f64>,
}

fn outside(x: f64, kind: &str, range: (f64, f64)) -> DynError {
    DynError::Track(format!(
        "a wheel at track x = {x:.3} m is outside the {kind} track [{:.3}, {:.3}] m",
        range.0, range.1
    ))
}

impl<'a> RailState<'a> {
    pub fn new(model: &'a TrackModel) -> DynResult<RailState<'a>> {
        Ok(match model {
            TrackModel::Rigid => RailState::Rigid,
            TrackModel::Modal(t) => {
                let n = t.n_modes();
                let zeta = t
                    .omega
                    .iter()
                    .map(|w| match t.rayleigh {
                        Some((al, be)) => al / (2.0 * w) + be * w / 2.0,
                        None => t.damping_ratio,
                    })
                    .collect();
                RailState::Modal(ModalState {
                    track: t,
                    zeta,
                    q: vec![0.0; n],
                    v: vec![0.0; n],
                    a: vec![0.0; n],
                    g: vec![0.0; n],
                    b: vec![0.0; n],
                    gb: vec![0.0; n],
                    g_res: vec![0.0; n],
                    c: vec![0.0; n],
                    u: Vec::new(),
                    u_hat: vec![0.0; n],
                    v_tilde: vec![0.0; n],
                    nm: None,
                    points: Vec::new(),
                    phi: Vec::new(),
                    p_last: Vec::new(),
                })
            }
            TrackModel::Fem(f) => {
                let a = &f.assembled;
                let n = a.dofs.n_dofs;
                let k = Csc::from_faer(&a.k, "K")?;
                let m = Csc::from_faer(&a.m, "M")?;
                let c = match f.params.damping {
                    FemDamping::Layers => Some(Csc::from_faer(&a.c, "C")?),
                    FemDamping::None => None,
                    FemDamping::Rayleigh(al, be) => {
                        let c = Csc::combine(&[(al, &m), (be, &k)], "Rayleigh damping")?;
                        Some(Csc::from_faer(&c, "C")?)
                    }
                };
                RailState::Fem(Box::new(FemState {
                    track: f,
                    rail: RailGeometry::from_assembled(a),
                    k,
                    m,
                    c,
                    u: vec![0.0; n],
                    v: vec![0.0; n],
                    a: vec![0.0; n],
                    u_free: vec![0.0; n],
                    u_hat: vec![0.0; n],
                    v_tilde: vec![0.0; n],
                    eff: None,
                    stat: None,
                    nm: None,
                    points: Vec::new(),
                    work: vec![0.0; n],
                }))
            }
        })
    }

    /// Static compliance matrix (n×n, row-major) between the contact positions `xs`.
    pub fn static_compliance(&mut self, xs: &[f64], g: &mut [f64]) -> DynResult<()> {
        let n = xs.len();
        g.iter_mut().for_each(|v| *v = 0.0);
        match self {
            RailState::Rigid => {}
            RailState::Modal(s) => {
                let t = s.track;
                let pts = locate_all(xs, |x| t.locate(x), t.rail_range(), "modal")?;
                for i in 0..n {
                    for j in 0..n {
                        g[i * n + j] = t.static_flexibility(xs[i], xs[j]).unwrap_or(0.0);
                    }
                }
                drop(pts);
            }
            RailState::Fem(s) => {
                s.ensure_static()?;
                let pts = locate_all(xs, |x| s.rail.locate(x), s.rail.range(), "FEM")?;
                if let Some((_, flex)) = &s.stat {
                    for i in 0..n {
                        for j in 0..n {
                            g[i * n + j] = if (xs[i] - xs[j]).abs() <= s.track.band {
                                flex.between(&pts[i], &pts[j])
                            } else {
                                0.0
                            };
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Sets the state to the static deflection under forces `p` at `xs`, at rest.
    pub fn set_static(&mut self, xs: &[f64], p: &[f64]) -> DynResult<()> {
        match self {
            RailState::Rigid => {}
            RailState::Modal(s) => {
                let t = s.track;
                let nmodes = t.n_modes();
                s.points = locate_all(xs, |x| t.locate(x), t.rail_range(), "modal")?
                    .into_iter()
                    .zip(xs.iter().copied())
                    .collect();
                s.phi = vec![vec![0.0; nmodes]; xs.len()];
                for (c, (pt, _)) in s.points.iter().enumerate() {
                    t.shapes_at(pt, &mut s.phi[c]);
                }
                for j in 0..nmodes {
                    let f: f64 = s.phi.iter().zip(p).map(|(ph, pc)| ph[j] * pc).sum();
                    s.q[j] = f / (t.omega[j] * t.omega[j]);
                    s.v[j] = 0.0;
                    s.a[j] = 0.0;
                }
                s.p_last = p.to_vec();
            }
            RailState::Fem(s) => {
                s.ensure_static()?;
                let pts = locate_all(xs, |x| s.rail.locate(x), s.rail.range(), "FEM")?;
                let mut f = vec![0.0; s.u.len()];
                add_point_forces(&s.track.assembled, &pts, p, &mut f);
                if let Some((llt, _)) = &s.stat {
                    crate::sparse::solve_vec(llt, &mut f);
                }
                s.u = f;
                s.v.iter_mut().for_each(|v| *v = 0.0);
                s.a.iter_mut().for_each(|v| *v = 0.0);
                s.points = pts.into_iter().zip(xs.iter().copied()).collect();
            }
        }
        Ok(())
    }

    /// Prepares a step size (factorisation for the FEM track).
    pub fn set_step(&mut self, nm: Newmark) -> DynResult<()> {
        match self {
            RailState::Rigid => {}
            RailState::Modal(s) => {
                for j in 0..s.track.n_modes() {
                    let w = s.track.omega[j];
                    s.c[j] = 2.0 * s.zeta[j] * w;
                    s.g[j] = 1.0 / (nm.a0 + nm.a1 * s.c[j] + w * w);
                    s.g_res[j] = s.g[j] - 1.0 / (w * w);
                }
                s.nm = Some(nm);
            }
            RailState::Fem(s) => {
                let mut terms = vec![(1.0, &s.k), (nm.a0, &s.m)];
                if let Some(c) = &s.c {
                    terms.push((nm.a1, c));
                }
                let keff = Csc::combine(&terms, "effective stiffness assembly")?;
                let llt = cholesky(&keff, "Cholesky factor of the FEM effective stiffness")?;
                let flex = BandedFlex::new(
                    &Csc::from_faer(&keff, "effective stiffness")?,
                    &s.track.assembled.dofs,
                    s.track.band,
                )?;
                s.eff = Some((llt, flex));
                s.nm = Some(nm);
            }
        }
        Ok(())
    }

    /// Free deflection at the contacts `xs` (end of step, P = 0) and step compliance G.
    pub fn predict(&mut self, xs: &[f64], w_free: &mut [f64], g: &mut [f64]) -> DynResult<()> {
        let n = xs.len();
        w_free.iter_mut().for_each(|v| *v = 0.0);
        g.iter_mut().for_each(|v| *v = 0.0);
        match self {
            RailState::Rigid => Ok(()),
            RailState::Modal(s) => s.predict(xs, w_free, g),
            RailState::Fem(s) => {
                let nm =
                    s.nm.ok_or_else(|| DynError::Track("step size not set".into()))?;
                let pts = locate_all(xs, |x| s.rail.locate(x), s.rail.range(), "FEM")?;
                for i in 0..s.u.len() {
                    let (uh, vt) = nm.predict(s.u[i], s.v[i], s.a[i]);
                    s.u_hat[i] = uh;
                    s.v_tilde[i] = vt;
                }
                // rhs = M·a0·û + C·(a1·û − ṽ)
                for i in 0..s.u.len() {
                    s.work[i] = nm.a0 * s.u_hat[i];
                }
                s.m.mul_vec(&s.work, &mut s.u_free);
                if let Some(c) = &s.c {
                    for i in 0..s.u.len() {
                        s.work[i] = nm.a1 * s.u_hat[i] - s.v_tilde[i];
                    }
                    let mut cv = vec![0.0; s.u.len()];
                    c.mul_vec(&s.work, &mut cv);
                    for (u, c) in s.u_free.iter_mut().zip(&cv) {
                        *u += c;
                    }
                }
                let (llt, flex) = s
                    .eff
                    .as_ref()
                    .ok_or_else(|| DynError::Track("step size not set".into()))?;
                crate::sparse::solve_vec(llt, &mut s.u_free);
                let dofs = &s.track.assembled.dofs;
                for (c, p) in pts.iter().enumerate() {
                    w_free[c] = point_value(dofs, p, &s.u_free);
                    for d in 0..n {
                        if (xs[c] - xs[d]).abs() <= s.track.band {
                            g[c * n + d] = flex.between(p, &pts[d]);
                        }
                    }
                }
                s.points = pts.into_iter().zip(xs.iter().copied()).collect();
                Ok(())
            }
        }
    }

    /// Advances the state with the converged contact forces of this step.
    pub fn commit(&mut self, p: &[f64]) -> DynResult<()> {
        match self {
            RailState::Rigid => {}
            RailState::Modal(s) => s.commit(p)?,
            RailState::Fem(s) => {
                let nm =
                    s.nm.ok_or_else(|| DynError::Track("step size not set".into()))?;
                let pts: Vec<RailPoint> = s.points.iter().map(|(pt, _)| *pt).collect();
                let mut f = vec![0.0; s.u.len()];
                add_point_forces(&s.track.assembled, &pts, p, &mut f);
                if let Some((llt, _)) = &s.eff {
                    crate::sparse::solve_vec(llt, &mut f);
                }
                for i in 0..s.u.len() {
                    let u1 = s.u_free[i] + f[i];
                    let (a1, v1) = nm.correct(u1, s.u_hat[i], s.v_tilde[i]);
                    s.u[i] = u1;
                    s.v[i] = v1;
                    s.a[i] = a1;
                }
                if let Some(i) = s.u.iter().position(|v| !v.is_finite()) {
                    return Err(DynError::NonFinite {
                        stage: "FEM track integration",
                        what: format!("track dof {i}"),
                    });
                }
            }
        }
        Ok(())
    }

    /// Current rail deflection at track x (m); None outside the rail.
    pub fn deflection(&self, x: f64) -> Option<f64> {
        match self {
            RailState::Rigid => Some(0.0),
            RailState::Modal(s) => s.deflection(x),
            RailState::Fem(s) => {
                let p = s.rail.locate(x)?;
                Some(point_value(&s.track.assembled.dofs, &p, &s.u))
            }
        }
    }

    /// Apparent high-frequency mass of the track at x (kg) for the contact-frequency check:
    /// 1/Σφ_j(x)² for the modal track, the rail mass of the element under x for the FEM
    /// track, infinite for a rigid rail.
    pub fn apparent_mass(&self, x: f64) -> f64 {
        match self {
            RailState::Rigid => f64::INFINITY,
            RailState::Modal(s) => match s.track.shapes_at_x(x) {
                Some(phi) => {
                    let m: f64 = phi.iter().map(|v| v * v).sum();
                    if m > 0.0 {
                        1.0 / m
                    } else {
                        f64::INFINITY
                    }
                }
                None => f64::INFINITY,
            },
            RailState::Fem(s) => match s.rail.locate(x) {
                Some(p) => s
                    .rail
                    .elements
                    .get(p.element)
                    .map(|e| e.rho_a * e.length)
                    .unwrap_or(f64::INFINITY),
                None => f64::INFINITY,
            },
        }
    }

    /// Total mechanical energy of the track (J): ½vᵀMv + ½uᵀKu.
    pub fn energy(&self) -> f64 {
        match self {
            RailState::Rigid => 0.0,
            RailState::Modal(s) => {
                s.q.iter()
                    .zip(&s.v)
                    .zip(&s.track.omega)
                    .map(|((q, v), w)| 0.5 * (v * v + w * w * q * q))
                    .sum()
            }
            RailState::Fem(s) => {
                let mut y = vec![0.0; s.u.len()];
                s.m.mul_vec(&s.v, &mut y);
                let kin: f64 = s.v.iter().zip(&y).map(|(a, b)| a * b).sum();
                s.k.mul_vec(&s.u, &mut y);
                let pot: f64 = s.u.iter().zip(&y).map(|(a, b)| a * b).sum();
                0.5 * (kin + pot)
            }
        }
    }
}

impl<'a> ModalState<'a> {
    fn predict(&mut self, xs: &[f64], w_free: &mut [f64], g: &mut [f64]) -> DynResult<()> {
        let nm = self
            .nm
            .ok_or_else(|| DynError::Track("step size not set".into()))?;
        let t = self.track;
        let n = xs.len();
        let nmodes = t.n_modes();
        self.points.clear();
        for &x in xs {
            let p = t
                .locate(x)
                .ok_or_else(|| outside(x, "modal", t.rail_range()))?;
            self.points.push((p, x));
        }
        if self.phi.len() != n {
            self.phi = vec![vec![0.0; nmodes]; n];
        }
        for (c, (p, _)) in self.points.iter().enumerate() {
            t.shapes_at(p, &mut self.phi[c]);
        }
        let residual = t.has_residual();
        for j in 0..nmodes {
            let (uh, vt) = nm.predict(self.q[j], self.v[j], self.a[j]);
            self.u_hat[j] = uh;
            self.v_tilde[j] = vt;
            self.b[j] = nm.a0 * uh + self.c[j] * (nm.a1 * uh - vt);
            self.gb[j] = self.g[j] * self.b[j];
        }
        // With residual flexibility G = Σφφ·g + F − Σφφ/ω² = Σφφ·(g − 1/ω²) + F.
        if self.u.len() != n {
            self.u = vec![vec![0.0; nmodes]; n];
        }
        for c in 0..n {
            let ph = &self.phi[c];
            w_free[c] = ph.iter().zip(&self.gb).map(|(p, gb)| p * gb).sum();
            let gr = if residual { &self.g_res } else { &self.g };
            for ((u, p), w) in self.u[c].iter_mut().zip(ph).zip(gr) {
                *u = p * w;
            }
        }
        for c in 0..n {
            for d in c..n {
                let mut s: f64 = self.u[c].iter().zip(&self.phi[d]).map(|(a, b)| a * b).sum();
                let (pc, xc) = &self.points[c];
                let (pdd, xd) = &self.points[d];
                s += t.full_flexibility(pc, pdd, *xc, *xd).unwrap_or(0.0);
                g[c * n + d] = s;
                g[d * n + c] = s;
            }
        }
        Ok(())
    }

    fn commit(&mut self, p: &[f64]) -> DynResult<()> {
        let nm = self
            .nm
            .ok_or_else(|| DynError::Track("step size not set".into()))?;
        for j in 0..self.track.n_modes() {
            let f: f64 = self.phi.iter().zip(p).map(|(ph, pc)| ph[j] * pc).sum();
            let q1 = self.g[j] * (f + self.b[j]);
            let (a1, v1) = nm.correct(q1, self.u_hat[j], self.v_tilde[j]);
            if !q1.is_finite() || !v1.is_finite() {
                return Err(DynError::NonFinite {
                    stage: "modal track integration",
                    what: format!("mode {} ({:.1} Hz)", j + 1, self.track.frequencies_hz[j]),
                });
            }
            self.q[j] = q1;
            self.v[j] = v1;
            self.a[j] = a1;
        }
        self.p_last.clear();
        self.p_last.extend_from_slice(p);
        Ok(())
    }

    fn deflection(&self, x: f64) -> Option<f64> {
        let t = self.track;
        let pt = t.locate(x)?;
        let mut phi = vec![0.0; t.n_modes()];
        t.shapes_at(&pt, &mut phi);
        let mut w: f64 = phi.iter().zip(&self.q).map(|(a, b)| a * b).sum();
        for ((point, phc), f) in self.points.iter().zip(&self.phi).zip(&self.p_last) {
            w += t.residual(&pt, &point.0, &phi, phc, x, point.1) * f;
        }
        Some(w)
    }
}

impl<'a> FemState<'a> {
    fn ensure_static(&mut self) -> DynResult<()> {
        if self.stat.is_none() {
            let llt = cholesky(
                &self.track.assembled.k,
                "Cholesky factor of the FEM stiffness",
            )?;
            let flex = BandedFlex::new(&self.k, &self.track.assembled.dofs, self.track.band)?;
            self.stat = Some((llt, flex));
        }
        Ok(())
    }
}

fn locate_all(
    xs: &[f64],
    f: impl Fn(f64) -> Option<RailPoint>,
    range: (f64, f64),
    kind: &str,
) -> DynResult<Vec<RailPoint>> {
    xs.iter()
        .map(|&x| f(x).ok_or_else(|| outside(x, kind, range)))
        .collect()
}

fn point_value(dofs: &dvti_fem::DofMap, p: &RailPoint, u: &[f64]) -> f64 {
    let d = dofs.element_dofs(p.element);
    (0..4).map(|k| p.n[k] * u[d[k]]).sum()
}

fn add_point_forces(a: &Assembled, pts: &[RailPoint], p: &[f64], f: &mut [f64]) {
    for (pt, pc) in pts.iter().zip(p) {
        let d = a.dofs.element_dofs(pt.element);
        for k in 0..4 {
            f[d[k]] += pt.n[k] * pc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal_track::{ModalTrack, ModalTrackParams};
    use dvti_fem::{assemble, Mesh, Rail, SeatSupport, Track};

    /// Released from a static deflection without damping, the average-acceleration scheme
    /// conserves ½vᵀMv + ½uᵀKu exactly (to rounding, 1e-10 relative) for the modal and the
    /// full FEM track, once the load is gone (during the release step the trapezoidal rule
    /// lets the vanishing load do work, so the reference is taken after it).
    #[test]
    fn undamped_free_vibration_conserves_energy() {
        let track = Track::uniform(
            Rail::r60e2(),
            SeatSupport::dissertation_ballasted(500e6, 110e6),
            0.6,
            30,
            0.3,
        )
        .unwrap();
        let a = assemble(&track, &Mesh::default()).unwrap();
        let (modal, _) = ModalTrack::from_assembled(
            &a,
            &ModalTrackParams {
                damping_ratio: 0.0,
                residual_flexibility: false,
                ..Default::default()
            },
        )
        .unwrap();
        let models = [
            TrackModel::Modal(modal),
            TrackModel::Fem(
                FemTrack::new(
                    a,
                    FemTrackParams {
                        damping: FemDamping::None,
                        ..Default::default()
                    },
                )
                .unwrap(),
            ),
        ];
        for model in &models {
            let mut s = RailState::new(model).unwrap();
            s.set_static(&[8.1], &[1e5]).unwrap();
            s.set_step(Newmark::new(1e-4, 0.25, 0.5)).unwrap();
            let (mut w, mut g) = (vec![0.0; 1], vec![0.0; 1]);
            s.predict(&[8.1], &mut w, &mut g).unwrap();
            s.commit(&[0.0]).unwrap();
            let e0 = s.energy();
            let mut max_dev = 0.0f64;
            for _ in 0..500 {
                s.predict(&[8.1], &mut w, &mut g).unwrap();
                s.commit(&[0.0]).unwrap();
                max_dev = max_dev.max((s.energy() - e0).abs());
            }
            println!(
                "{}: E0 = {e0:.6e} J, max deviation {max_dev:.3e} J",
                model.kind()
            );
            assert!(
                e0 > 0.0 && max_dev < 1e-10 * e0,
                "{}: {max_dev} of {e0}",
                model.kind()
            );
        }
    }
}
