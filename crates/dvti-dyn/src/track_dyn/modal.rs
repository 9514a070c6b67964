//! The modal track's step: per-mode Newmark with the residual flexibility carrying the
//! static part of the truncated modes.

use super::*;

impl<'a> ModalState<'a> {
    pub(super) fn predict(
        &mut self,
        xs: &[f64],
        w_free: &mut [f64],
        g: &mut [f64],
    ) -> DynResult<()> {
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

    pub(super) fn commit(&mut self, p: &[f64]) -> DynResult<()> {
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

    pub(super) fn deflection(&self, x: f64) -> Option<f64> {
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
