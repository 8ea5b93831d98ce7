//! The stiff linear part of a diagram: its parts' declared linear parts
//! ([`crate::block::Block::linear_part`]) composed through the diagram's Dirac structure, frozen at a state.
//!
//! # Math
//! Each declaring part `p` gives `δẋ_p = A_p δx_p + B_p δu_p`, `δy_p = C_p δx_p + D_p δu_p`
//! and a storage Hessian `Q_p`; a part that declares nothing contributes `δy_p = 0`,
//! `δẋ_p = 0`. The Dirac structure with its moduli frozen at `(t, x₀)` relates
//! `δu = W δy + E δu_e` (see [`super`]), so the closed loop is again linear:
//! `δẋ = L δx + B_e δu_e`, `δy_e = C_e δx + D_e δu_e`. Its columns are computed by
//! propagating unit vectors through the diagram's own evaluation order (the schedule that
//! resolves feedthrough before it is read), so no algebraic loop is solved and a diagram of
//! diagrams composes (a diagram is a block with a linear part again). `Q = diag(Q_p)`: a
//! power-conserving interconnection of parts passive in `½xᵀQ_p x` is passive in `½xᵀQx`
//! (van der Schaft & Jeltsema 2014, sec. 2.4), which is what the IMEX integrator books in.
//!
//! # Allocation
//! None: the parts' matrices and the propagated vectors live in the caller's scratch of
//! [`crate::block::Block::linear_scratch_len`] values.

use crate::block::{LinearPart, port_values_len};

use super::composite::Diagram;
use super::schedule::Step;

/// `y[..rows] += M[.., col] · s` for the column-major `rows × cols` matrix `m`.
#[inline]
fn add_column(y: &mut [f64], m: &[f64], rows: usize, col: usize, s: f64) {
    let c = &m[col * rows..(col + 1) * rows];
    for (yi, mi) in y.iter_mut().zip(c) {
        *yi += mi * s;
    }
}

/// `y += M v` for the column-major `rows × v.len()` matrix `m`, skipping zero entries of `v`.
#[inline]
fn add_mul(y: &mut [f64], m: &[f64], rows: usize, v: &[f64]) {
    for (j, &vj) in v.iter().enumerate() {
        if vj != 0.0 {
            add_column(y, m, rows, j, vj);
        }
    }
}

impl Diagram {
    /// Whether any part declares a linear part.
    pub(crate) fn any_linear(&self) -> bool {
        self.parts.iter().any(|p| p.block.has_linear_part())
    }

    /// The scratch [`Self::linear_into`] needs.
    pub(crate) fn linear_len(&self) -> usize {
        let mut matrices = 0;
        let mut child = 0;
        for p in self.parts.iter().filter(|p| p.block.has_linear_part()) {
            matrices += LinearPart::len(p.nx, p.nv);
            child = child.max(p.block.linear_scratch_len());
        }
        self.mod_len + matrices + 2 * self.nv + child
    }

    /// Writes the closed-loop linear part at `(t, x)` into `out` (zeroed by the caller).
    pub(crate) fn linear_into(&self, t: f64, x: &[f64], out: LinearPart<'_>, scratch: &mut [f64]) {
        let (mods, rest) = scratch.split_at_mut(self.mod_len);
        self.modulations(t, x, mods);
        let mut matrices = 0;
        for p in self.parts.iter().filter(|p| p.block.has_linear_part()) {
            matrices += LinearPart::len(p.nx, p.nv);
        }
        let (mats, rest) = rest.split_at_mut(matrices);
        let (u, rest) = rest.split_at_mut(self.nv);
        let (y, child) = rest.split_at_mut(self.nv);
        // Each declaring part's matrices, at its offset in `mats` (`usize::MAX`: none).
        mats.fill(0.0);
        let mut off = 0;
        for p in self.parts.iter().filter(|p| p.block.has_linear_part()) {
            let len = LinearPart::len(p.nx, p.nv);
            let part = LinearPart::split(&mut mats[off..off + len], p.nx, p.nv);
            p.block
                .linear_part(t, &x[p.x_off..p.x_off + p.nx], part, child);
            off += len;
        }
        let offsets = |pi: usize| -> Option<usize> {
            if !self.parts[pi].block.has_linear_part() {
                return None;
            }
            Some(
                self.parts[..pi]
                    .iter()
                    .filter(|p| p.block.has_linear_part())
                    .map(|p| LinearPart::len(p.nx, p.nv))
                    .sum(),
            )
        };
        let (nx, ne) = (self.nx, port_values_len(&self.ports));
        // Q = diag(Q_p).
        for (pi, p) in self.parts.iter().enumerate() {
            if let Some(o) = offsets(pi) {
                let q = &mats[o + p.nx * p.nx + 2 * p.nx * p.nv + p.nv * p.nv..][..p.nx * p.nx];
                for c in 0..p.nx {
                    for r in 0..p.nx {
                        out.q[(p.x_off + c) * nx + p.x_off + r] = q[c * p.nx + r];
                    }
                }
            }
        }
        for col in 0..nx + ne {
            u.fill(0.0);
            y.fill(0.0);
            // The unit state (in part `home`, local index `local`) or unit exported input.
            let (home, local) = if col < nx {
                let pi = self
                    .parts
                    .iter()
                    .position(|p| (p.x_off..p.x_off + p.nx).contains(&col))
                    .unwrap_or(usize::MAX);
                (
                    pi,
                    col.wrapping_sub(self.parts.get(pi).map_or(0, |p| p.x_off)),
                )
            } else {
                let mut k = col - nx;
                for e in &self.exports {
                    if k < e.spec.dim {
                        u[e.off + k] = 1.0;
                        break;
                    }
                    k -= e.spec.dim;
                }
                (usize::MAX, 0)
            };
            for step in &self.steps {
                match *step {
                    Step::Output(pi) => {
                        let Some(o) = offsets(pi) else { continue };
                        let p = &self.parts[pi];
                        let (nxp, nvp) = (p.nx, p.nv);
                        let c = &mats[o + nxp * nxp + nxp * nvp..][..nvp * nxp];
                        let d = &mats[o + nxp * nxp + 2 * nxp * nvp..][..nvp * nvp];
                        let yp = &mut y[p.v_off..p.v_off + nvp];
                        if pi == home {
                            add_column(yp, c, nvp, local, 1.0);
                        }
                        add_mul(yp, d, nvp, &u[p.v_off..p.v_off + nvp]);
                    }
                    Step::Resolve { element, member } => {
                        super::composite::resolve(&self.elements[element], member, y, u, mods);
                    }
                }
            }
            for (pi, p) in self.parts.iter().enumerate() {
                let Some(o) = offsets(pi) else { continue };
                let (nxp, nvp) = (p.nx, p.nv);
                let a = &mats[o..o + nxp * nxp];
                let b = &mats[o + nxp * nxp..][..nxp * nvp];
                let dst = if col < nx {
                    &mut out.a[col * nx + p.x_off..col * nx + p.x_off + nxp]
                } else {
                    &mut out.b[(col - nx) * nx + p.x_off..(col - nx) * nx + p.x_off + nxp]
                };
                if pi == home {
                    add_column(dst, a, nxp, local, 1.0);
                }
                add_mul(dst, b, nxp, &u[p.v_off..p.v_off + nvp]);
            }
            let mut k = 0;
            for e in &self.exports {
                for i in 0..e.spec.dim {
                    let v = y[e.off + i];
                    if col < nx {
                        out.c[col * ne + k] = v;
                    } else {
                        out.d[(col - nx) * ne + k] = v;
                    }
                    k += 1;
                }
            }
        }
    }
}
