//! The full FEM track's step helpers: its static factorisation and the consistent point
//! loads and readings at the wheels.

use super::*;

impl<'a> FemState<'a> {
    pub(super) fn ensure_static(&mut self) -> DynResult<()> {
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

pub(super) fn locate_all(
    xs: &[f64],
    f: impl Fn(f64) -> Option<RailPoint>,
    range: (f64, f64),
    kind: &str,
) -> DynResult<Vec<RailPoint>> {
    xs.iter()
        .map(|&x| f(x).ok_or_else(|| outside(x, kind, range)))
        .collect()
}

pub(super) fn point_value(dofs: &dvti_fem::DofMap, p: &RailPoint, u: &[f64]) -> f64 {
    let d = dofs.element_dofs(p.element);
    (0..4).map(|k| p.n[k] * u[d[k]]).sum()
}

pub(super) fn add_point_forces(a: &Assembled, pts: &[RailPoint], p: &[f64], f: &mut [f64]) {
    for (pt, pc) in pts.iter().zip(p) {
        let d = a.dofs.element_dofs(pt.element);
        for k in 0..4 {
            f[d[k]] += pt.n[k] * pc;
        }
    }
}
