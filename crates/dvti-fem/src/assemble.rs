//! Assembly of the sparse stiffness K, consistent mass M and damping C of the track.
//!
//! Dof numbering: rail node `i` has w = 2i and θ = 2i+1 (w positive downward); then, seat by
//! seat, the sleeper dof (if the sleeper has mass) followed by the ballast dof (if the ballast
//! has mass). Layer springs in series without a mass between them are combined into one
//! spring; the static stiffness is exact, the damper uses the low-frequency equivalent of the
//! series Kelvin–Voigt chain, c = k²·Σ cᵢ/kᵢ² (first order in ω of the series compliance).

use crate::element::BeamElement;
use crate::error::{FemError, FemResult};
use crate::model::{BeamTheory, Mesh, SpringDamper, Track};
use faer::sparse::{SparseColMat, Triplet};
use serde::Serialize;

/// A layer of the seat chain, to say which layers an assembled spring combines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Layer {
    /// Rail pad.
    Pad,
    /// Under sleeper pad.
    UnderSleeperPad,
    /// Ballast.
    Ballast,
    /// Sub-ballast mat.
    SubBallastMat,
    /// Subgrade.
    Subgrade,
}

/// One assembled support spring (possibly several layers combined in series).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SupportSpring {
    /// Seat index.
    pub seat: usize,
    /// Upper dof (rail w, sleeper or ballast dof).
    pub top: usize,
    /// Lower dof; `None` = fixed ground.
    pub bottom: Option<usize>,
    /// Combined static stiffness (N/m).
    pub stiffness: f64,
    /// Combined damping (N·s/m).
    pub damping: f64,
    /// Layers combined into this spring, top to bottom, with their own stiffness (N/m).
    pub layers: Vec<(Layer, f64)>,
}

/// Where everything lives in the global dof vector.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DofMap {
    /// Rail node positions (m), increasing.
    pub node_x: Vec<f64>,
    /// Deflection dof of each rail node.
    pub node_w: Vec<usize>,
    /// Rotation dof of each rail node.
    pub node_theta: Vec<usize>,
    /// Rail node index of each seat.
    pub seat_node: Vec<usize>,
    /// Sleeper dof of each seat (`None` when the sleeper is massless and was condensed).
    pub sleeper: Vec<Option<usize>>,
    /// Ballast dof of each seat (`None` when the ballast is massless).
    pub ballast: Vec<Option<usize>>,
    /// Total number of dofs.
    pub n_dofs: usize,
}

impl DofMap {
    /// The element containing x and the local coordinate ξ ∈ [0, 1] in it, or `None` when x
    /// is outside the rail. Element `e` spans nodes `e` and `e + 1`.
    pub fn locate(&self, x: f64) -> Option<(usize, f64)> {
        let first = *self.node_x.first()?;
        let last = *self.node_x.last()?;
        if !x.is_finite() || x < first || x > last || self.node_x.len() < 2 {
            return None;
        }
        // First node strictly greater than x, clamped so the last node maps to the last element.
        let upper = self.node_x.partition_point(|&n| n <= x);
        let e = upper.saturating_sub(1).min(self.node_x.len() - 2);
        let (x0, x1) = (self.node_x[e], self.node_x[e + 1]);
        Some((e, ((x - x0) / (x1 - x0)).clamp(0.0, 1.0)))
    }

    /// Global dofs [w₁, θ₁, w₂, θ₂] of element `e`.
    pub fn element_dofs(&self, e: usize) -> [usize; 4] {
        [
            self.node_w[e],
            self.node_theta[e],
            self.node_w[e + 1],
            self.node_theta[e + 1],
        ]
    }
}

/// The assembled track: matrices, dof map, elements and support springs.
#[derive(Debug, Clone)]
pub struct Assembled {
    /// Stiffness matrix (N/m, N, N·m per unit dof), symmetric positive definite, full storage.
    pub k: SparseColMat<usize, f64>,
    /// Consistent mass matrix (rail) plus lumped sleeper and ballast masses (kg, kg·m²).
    pub m: SparseColMat<usize, f64>,
    /// Damping matrix of the layer dampers only (N·s/m).
    pub c: SparseColMat<usize, f64>,
    /// Dof map.
    pub dofs: DofMap,
    /// Rail elements; element `e` spans rail nodes `e`, `e + 1`.
    pub elements: Vec<BeamElement>,
    /// Support springs (in seat order, top to bottom within a seat).
    pub springs: Vec<SupportSpring>,
    /// Beam theory used.
    pub theory: BeamTheory,
}

/// Largest number of rail nodes a model may have (guards allocations on absurd input).
pub const MAX_RAIL_NODES: usize = 50_000_000;

/// Rail node positions: overhang, then `elements_per_bay` equal elements per bay.
fn rail_nodes(track: &Track, mesh: &Mesh) -> (Vec<f64>, Vec<usize>) {
    let n = track.seat_x.len();
    let epb = mesh.elements_per_bay;
    let mut x = Vec::with_capacity((n - 1) * epb + 1 + 2 * epb);
    let overhang_elements = |bay: f64| -> usize {
        if track.overhang > 0.0 {
            ((track.overhang / (bay / epb as f64)).round() as usize).max(1)
        } else {
            0
        }
    };
    let n_left = overhang_elements(track.seat_x[1] - track.seat_x[0]);
    for k in 0..n_left {
        x.push(track.seat_x[0] - track.overhang * (1.0 - k as f64 / n_left as f64));
    }
    let mut seat_node = Vec::with_capacity(n);
    for s in 0..n - 1 {
        seat_node.push(x.len());
        let (a, b) = (track.seat_x[s], track.seat_x[s + 1]);
        for k in 0..epb {
            x.push(a + (b - a) * k as f64 / epb as f64);
        }
    }
    seat_node.push(x.len());
    x.push(track.seat_x[n - 1]);
    let n_right = overhang_elements(track.seat_x[n - 1] - track.seat_x[n - 2]);
    for k in 1..=n_right {
        x.push(track.seat_x[n - 1] + track.overhang * k as f64 / n_right as f64);
    }
    (x, seat_node)
}

/// Series combination of layers: static stiffness exact, damping low-frequency equivalent.
fn combine(layers: &[(Layer, SpringDamper)]) -> (f64, f64) {
    let compliance: f64 = layers.iter().map(|(_, l)| 1.0 / l.stiffness).sum();
    let k = 1.0 / compliance;
    let c = k
        * k
        * layers
            .iter()
            .map(|(_, l)| l.damping / (l.stiffness * l.stiffness))
            .sum::<f64>();
    (k, c)
}

/// Symmetric triplet list with helpers for 2-dof springs.
#[derive(Default)]
struct Triplets(Vec<Triplet<usize, usize, f64>>);

impl Triplets {
    fn add(&mut self, i: usize, j: usize, v: f64) {
        self.0.push(Triplet::new(i, j, v));
    }
    fn spring(&mut self, top: usize, bottom: Option<usize>, k: f64) {
        self.add(top, top, k);
        if let Some(b) = bottom {
            self.add(b, b, k);
            self.add(top, b, -k);
            self.add(b, top, -k);
        }
    }
    fn build(&self, n: usize, stage: &'static str) -> FemResult<SparseColMat<usize, f64>> {
        SparseColMat::try_new_from_triplets(n, n, &self.0).map_err(|e| FemError::LinearAlgebra {
            stage,
            what: format!("{e:?}"),
        })
    }
}

/// Assembles K, M, C and the dof map of `track` discretised by `mesh`.
pub fn assemble(track: &Track, mesh: &Mesh) -> FemResult<Assembled> {
    track.validate()?;
    mesh.validate()?;
    let n = track.n_seats();
    let end_element = |bay: f64| track.overhang / (bay / mesh.elements_per_bay as f64);
    let overhang_nodes = end_element(track.seat_x[1] - track.seat_x[0])
        + end_element(track.seat_x[n - 1] - track.seat_x[n - 2]);
    let estimate = (n - 1) as f64 * mesh.elements_per_bay as f64 + overhang_nodes + 3.0;
    if estimate.is_nan() || estimate >= MAX_RAIL_NODES as f64 {
        return Err(FemError::Mesh(format!(
            "about {estimate:.0} rail nodes (limit {MAX_RAIL_NODES}); overhang or seat count too large"
        )));
    }
    let (node_x, seat_node) = rail_nodes(track, mesh);
    let n_nodes = node_x.len();
    let node_w: Vec<usize> = (0..n_nodes).map(|i| 2 * i).collect();
    let node_theta: Vec<usize> = (0..n_nodes).map(|i| 2 * i + 1).collect();
    let mut next = 2 * n_nodes;
    let mut sleeper = Vec::with_capacity(track.n_seats());
    let mut ballast = Vec::with_capacity(track.n_seats());
    let mut springs = Vec::with_capacity(3 * track.n_seats());
    let mut lumped: Vec<(usize, f64)> = Vec::new();

    for (seat, s) in track.supports.iter().enumerate() {
        let mut top = node_w[seat_node[seat]];
        let mut group: Vec<(Layer, SpringDamper)> = vec![(Layer::Pad, s.pad)];
        let mut close =
            |group: &mut Vec<(Layer, SpringDamper)>, top: usize, bottom: Option<usize>| {
                let (k, c) = combine(group);
                springs.push(SupportSpring {
                    seat,
                    top,
                    bottom,
                    stiffness: k,
                    damping: c,
                    layers: group.iter().map(|(l, sd)| (*l, sd.stiffness)).collect(),
                });
                group.clear();
            };
        let mut sleeper_dof = None;
        if s.sleeper_mass > 0.0 {
            let d = next;
            next += 1;
            close(&mut group, top, Some(d));
            lumped.push((d, s.sleeper_mass));
            sleeper_dof = Some(d);
            top = d;
        }
        if let Some(l) = s.under_sleeper_pad {
            group.push((Layer::UnderSleeperPad, l));
        }
        group.push((Layer::Ballast, s.ballast));
        let mut ballast_dof = None;
        if s.ballast_mass > 0.0 {
            let d = next;
            next += 1;
            close(&mut group, top, Some(d));
            lumped.push((d, s.ballast_mass));
            ballast_dof = Some(d);
            top = d;
        }
        if let Some(l) = s.sub_ballast_mat {
            group.push((Layer::SubBallastMat, l));
        }
        if let Some(l) = s.subgrade {
            group.push((Layer::Subgrade, l));
        }
        if !group.is_empty() {
            close(&mut group, top, None);
        }
        sleeper.push(sleeper_dof);
        ballast.push(ballast_dof);
    }
    let n_dofs = next;

    let mut kt = Triplets::default();
    let mut mt = Triplets::default();
    let mut ct = Triplets::default();
    let mut elements = Vec::with_capacity(n_nodes - 1);
    for e in 0..n_nodes - 1 {
        let el = BeamElement::new(&track.rail, node_x[e + 1] - node_x[e], mesh.theory);
        let dofs = [node_w[e], node_theta[e], node_w[e + 1], node_theta[e + 1]];
        let (ke, me) = (el.stiffness(), el.mass());
        for a in 0..4 {
            for b in 0..4 {
                kt.add(dofs[a], dofs[b], ke[a][b]);
                mt.add(dofs[a], dofs[b], me[a][b]);
            }
        }
        elements.push(el);
    }
    for s in &springs {
        kt.spring(s.top, s.bottom, s.stiffness);
        if s.damping > 0.0 {
            ct.spring(s.top, s.bottom, s.damping);
        }
    }
    for (d, m) in lumped {
        mt.add(d, d, m);
    }
    let dofs = DofMap {
        node_x,
        node_w,
        node_theta,
        seat_node,
        sleeper,
        ballast,
        n_dofs,
    };
    Ok(Assembled {
        k: kt.build(n_dofs, "stiffness assembly")?,
        m: mt.build(n_dofs, "mass assembly")?,
        c: ct.build(n_dofs, "damping assembly")?,
        dofs,
        elements,
        springs,
        theory: mesh.theory,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Rail, SeatSupport};

    fn full_seat() -> SeatSupport {
        SeatSupport {
            pad: SpringDamper {
                stiffness: 200e6,
                damping: 5e4,
            },
            sleeper_mass: 150.0,
            under_sleeper_pad: Some(SpringDamper {
                stiffness: 400e6,
                damping: 2e4,
            }),
            ballast: SpringDamper {
                stiffness: 150e6,
                damping: 6e4,
            },
            ballast_mass: 400.0,
            sub_ballast_mat: Some(SpringDamper::spring(80e6)),
            subgrade: Some(SpringDamper::spring(70e6)),
        }
    }

    /// Dof counts and the layer grouping: pad | USP+ballast | mat+subgrade.
    #[test]
    fn dof_map_and_layer_grouping() {
        let t = Track::uniform(Rail::r60e2(), full_seat(), 0.6, 5, 0.3).unwrap();
        let a = assemble(&t, &Mesh::default()).unwrap();
        // 4 bays x 4 + 1 nodes + 2 overhang elements of 0.15 m per side.
        assert_eq!(a.dofs.node_x.len(), 17 + 4);
        assert_eq!(a.dofs.n_dofs, 2 * 21 + 2 * 5);
        assert_eq!(a.springs.len(), 15);
        let g: Vec<usize> = a.springs[..3].iter().map(|s| s.layers.len()).collect();
        assert_eq!(g, vec![1, 2, 2]);
        // USP (400) + ballast (150) in series.
        let k = 1.0 / (1.0 / 400e6 + 1.0 / 150e6);
        assert!((a.springs[1].stiffness - k).abs() < 1e-6);
        // Node of seat 2 is at x = 1.2 m.
        assert!((a.dofs.node_x[a.dofs.seat_node[2]] - 1.2).abs() < 1e-12);
    }

    /// Total mass: a rigid unit translation of every dof gives rail + sleeper + ballast mass.
    #[test]
    fn mass_matrix_total_mass() {
        let t = Track::uniform(Rail::r60e2(), full_seat(), 0.6, 5, 0.3).unwrap();
        let a = assemble(&t, &Mesh::default()).unwrap();
        let mut total = 0.0;
        for j in 0..a.m.ncols() {
            let rows = a.m.symbolic().row_idx_of_col_raw(j);
            let vals = a.m.val_of_col(j);
            for (&i, &v) in rows.iter().zip(vals) {
                let is_theta = |d: usize| d < 2 * a.dofs.node_x.len() && d % 2 == 1;
                if !is_theta(i) && !is_theta(j) {
                    total += v;
                }
            }
        }
        let expect = 60.21 * (2.4 + 0.6) + 5.0 * (150.0 + 400.0);
        assert!(
            (total - expect).abs() < 1e-9 * expect,
            "{total} vs {expect}"
        );
    }

    /// Massless sleeper and ballast: every layer collapses into one spring to ground.
    #[test]
    fn massless_chain_collapses() {
        let mut s = full_seat();
        s.sleeper_mass = 0.0;
        s.ballast_mass = 0.0;
        let t = Track::uniform(Rail::r60e2(), s, 0.6, 3, 0.0).unwrap();
        let a = assemble(&t, &Mesh::default()).unwrap();
        assert_eq!(a.springs.len(), 3);
        assert_eq!(a.dofs.n_dofs, 2 * 9);
        assert!((a.springs[0].stiffness - s.total_stiffness()).abs() < 1e-6);
        assert!(a.springs[0].bottom.is_none());
    }
}
