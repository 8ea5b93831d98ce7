//! A table top with a straight, rounded edge: contact is lost beyond the edge.

use super::penalty::one_sided;
use super::validate::{finite, non_negative, positive};
use super::{Contact, Environment};
use crate::error::DynamicsError;
use nalgebra::{Isometry3, Vector2, Vector3, Vector6};

/// The parameters of a [`Table`] (a plain `Copy` struct; [`Table::try_new`] validates it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableParams {
    /// Height `z_t` of the table top \[m\] (the top's normal is the base frame's `+z`).
    pub height: f64,
    /// A point `(x, y)` of the edge line \[m\].
    pub edge_point: Vector2<f64>,
    /// The horizontal direction from the edge into the table (normalised by
    /// [`Table::try_new`]); the table covers `uᵀ((x, y) − e) ≥ 0`.
    pub inward: Vector2<f64>,
    /// Normal stiffness `k` \[N/m\].
    pub stiffness: f64,
    /// Normal damping `d` \[N·s/m\].
    pub damping: f64,
    /// Radius `r > 0` of the rounded edge \[m\].
    pub edge_radius: f64,
}

impl Default for TableParams {
    /// A table at `z = 0` covering `x ≤ 0`, `k = 10⁴ N/m`, no damping, `r = 5 mm`.
    fn default() -> Self {
        Self {
            height: 0.0,
            edge_point: Vector2::zeros(),
            inward: Vector2::new(-1.0, 0.0),
            stiffness: 1e4,
            damping: 0.0,
            edge_radius: 5e-3,
        }
    }
}

/// A horizontal table top with one straight edge: a one-sided spring-damper on the table
/// solid, whose edge is rounded, so that contact is lost smoothly beyond the edge.
///
/// # Math
/// In the vertical cross-section normal to the edge, with `s = uᵀ((x, y) − e)` the distance
/// into the table from the edge line and `z` the height, the table solid is the rounded
/// quarter-plane `{s ≥ 0, z ≤ z_t}` whose corner has radius `r`: the set of points within `r`
/// of the shrunk solid `C = {s ≥ r, z ≤ z_t − r}`. With `a = z − (z_t − r)`, `b = r − s`, the
/// signed distance to `C` is
///
/// ```text
/// σ = √(a² + b²)  (a > 0, b > 0: the rounded corner)      σ = a  (a > 0 ≥ b: the top)
/// σ = b           (b > 0 ≥ a: the vertical face)           σ = max(a, b)  (inside C)
/// ```
///
/// the penetration is `δ = max(0, r − σ)`, the outward normal `n = ∇σ`, and the contact law is
/// that of [`super::Wall`]: `f = max(0, kδ + dδ̇) n`, `S = ½kδ²` (Hunt-Crossley-style clip with
/// the vanishing energy booked as dissipation).
///
/// Why a rounded edge: a sharp cut (contact with the top plane only while `s ≥ 0`) would make
/// the potential `½kδ²` jump at the edge. A robot pressing into the table and crossing the
/// edge outwards would lose the stored energy (harmless), but one moving back in below the top
/// would gain `½kδ²` out of nothing: the environment would not be passive. With the rounded
/// edge, `σ` is the distance to a convex set, continuously differentiable outside `C`, so the
/// potential and the force are continuous while the penetration is below `r`; contact is lost
/// for every point beyond the edge line (`s < 0` gives `σ > r`). For penetrations deeper than
/// `r` the normal switches between the top and the face on the diagonal of `C` (the potential
/// stays continuous and passivity holds); choose `r` above the expected penetration
/// (`f/k`: 1 mm for 10 N on 10⁴ N/m).
///
/// # Units
/// `k` in N/m, `d` in N·s/m, lengths in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table {
    params: TableParams,
    inward: Vector3<f64>,
}

impl Table {
    /// A table from validated parameters (`inward` is normalised).
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming `table.height`, `table.edge_point`,
    /// `table.inward` (not finite or zero), `table.stiffness`, `table.edge_radius` (not
    /// finite and positive) or `table.damping` (not finite and non-negative).
    pub fn try_new(params: TableParams) -> Result<Self, DynamicsError> {
        finite("table.height", params.height)?;
        for (index, &value) in params.edge_point.iter().enumerate() {
            if !value.is_finite() {
                return Err(DynamicsError::InvalidParameter {
                    name: "table.edge_point",
                    index,
                    value,
                    reason: "must be finite",
                });
            }
        }
        let n = params.inward.norm();
        if !(n.is_finite() && n > 1e-12) {
            return Err(DynamicsError::InvalidParameter {
                name: "table.inward",
                index: 0,
                value: n,
                reason: "must be a finite, non-zero horizontal direction (its norm is given)",
            });
        }
        positive("table.stiffness", params.stiffness)?;
        non_negative("table.damping", params.damping)?;
        positive("table.edge_radius", params.edge_radius)?;
        let u = params.inward / n;
        Ok(Self {
            params: TableParams {
                inward: u,
                ..params
            },
            inward: Vector3::new(u.x, u.y, 0.0),
        })
    }

    /// The validated parameters (`inward` normalised).
    pub fn params(&self) -> &TableParams {
        &self.params
    }

    /// The signed distance `σ` of `p` to the shrunk solid and its gradient (the outward unit
    /// normal of the rounded table at the nearest point).
    fn distance(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let r = self.params.edge_radius;
        let s = self.params.inward.x * (p.x - self.params.edge_point.x)
            + self.params.inward.y * (p.y - self.params.edge_point.y);
        let a = p.z - (self.params.height - r);
        let b = r - s;
        // ∇a = e_z, ∇b = −u.
        let (sigma, ga, gb) = if a > 0.0 && b > 0.0 {
            let h = a.hypot(b);
            (h, a / h, b / h)
        } else if a >= b {
            (a, 1.0, 0.0)
        } else {
            (b, 0.0, 1.0)
        };
        (sigma, Vector3::z() * ga - self.inward * gb)
    }

    /// The penetration `δ = max(0, r − σ)` of the point `p` into the rounded table \[m\].
    pub fn penetration(&self, p: &Vector3<f64>) -> f64 {
        (self.params.edge_radius - self.distance(p).0).max(0.0)
    }
}

impl Environment for Table {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        let p = pose.translation.vector;
        let (sigma, n) = self.distance(&p);
        let v = twist.fixed_rows::<3>(0).into_owned();
        one_sided(
            self.params.edge_radius - sigma,
            &n,
            &v,
            self.params.stiffness,
            self.params.damping,
        )
    }

    fn surface_normal(&self, pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        let (sigma, n) = self.distance(&pose.translation.vector);
        (self.params.edge_radius - sigma > 0.0).then_some(n)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{arb_motion, check_balance};
    use super::*;
    use proptest::prelude::*;

    const R: f64 = 5e-3;

    /// The table `z ≤ 0.2`, `x ≤ 0.5`.
    fn table() -> Table {
        Table::try_new(TableParams {
            height: 0.2,
            edge_point: Vector2::new(0.5, 0.0),
            inward: Vector2::new(-2.0, 0.0),
            stiffness: 5e3,
            damping: 30.0,
            edge_radius: R,
        })
        .unwrap()
    }

    fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::translation(x, y, z)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7ab1e), ..ProptestConfig::default() })]

        /// Near the edge, penetration below `0.8 r` (so `σ ≥ 0.2 r`, where `σ` is C² with
        /// curvature ≤ 1/σ): `|S̈| ≤ k|v|²(1 + δ/σ) ≤ 5k|v|²`.
        #[test]
        fn power_balance_near_the_edge((pose, twist) in arb_motion(Vector3::new(0.5, 0.0, 0.2 + 0.3 * R), 0.5 * R)) {
            let t = table();
            let c = t.contact(&pose, &twist);
            let v = twist.fixed_rows::<3>(0).norm();
            check_balance(&t, &pose, &twist, 5.0 * t.params().stiffness * v * v)?;
            if let Some(n) = t.surface_normal(&pose) {
                prop_assert!(n.dot(&c.force()) >= 0.0, "the table pulls: {:?}", c);
            } else {
                prop_assert_eq!(c, Contact::NONE);
            }
        }

        /// Deep penetration (inside the shrunk solid, `σ` piecewise linear): `|S̈| ≤ k|v|²`.
        #[test]
        fn power_balance_deep((pose, twist) in arb_motion(Vector3::new(0.5 - 3.0 * R, 0.0, 0.2 - 3.0 * R), 1.5 * R)) {
            let t = table();
            let v = twist.fixed_rows::<3>(0).norm();
            check_balance(&t, &pose, &twist, t.params().stiffness * v * v)?;
        }

        /// Every point beyond the edge line is out of contact, at any height.
        #[test]
        fn contact_is_lost_beyond_the_edge(dx in 0.0..0.1_f64, y in -1.0..1.0_f64, z in -1.0..1.0_f64) {
            let t = table();
            let c = t.contact(&at(0.5 + dx + 1e-12, y, z), &Vector6::new(0.0, 0.0, -1.0, 0.0, 0.0, 0.0));
            prop_assert_eq!(c, Contact::NONE);
        }
    }

    #[test]
    fn top_and_face_behave_like_walls() {
        let t = table();
        // On the top, far from the edge: force up, kδ.
        let c = t.contact(&at(0.0, 3.0, 0.2 - 1e-3), &Vector6::zeros());
        assert!((c.force() - Vector3::new(0.0, 0.0, 5.0)).norm() < 1e-9);
        // On the vertical face, well below the top: force outward (+x).
        let c = t.contact(&at(0.5 - 1e-3, 0.0, 0.0), &Vector6::zeros());
        assert!((c.force() - Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-9);
    }

    /// Sliding off the edge while pressing 1 mm into the top: the force is Lipschitz in the
    /// position (constant `k(1 + δ/σ) ≤ k(1 + 1/4)` since `σ ≥ r − 1 mm = 4 mm`), turns
    /// smoothly from vertical to outward, and vanishes before the edge line.
    #[test]
    fn force_is_continuous_across_the_rounded_edge() {
        let t = table();
        let k = t.params().stiffness;
        let step = 1e-6;
        let mut prev = t.contact(&at(0.5 - 2.0 * R, 0.0, 0.2 - 1e-3), &Vector6::zeros());
        let mut lost_at = None;
        let mut x = 0.5 - 2.0 * R;
        while x < 0.5 + R {
            x += step;
            let c = t.contact(&at(x, 0.0, 0.2 - 1e-3), &Vector6::zeros());
            let jump = (c.force() - prev.force()).norm();
            assert!(
                jump <= 1.25 * k * step * (1.0 + 1e-9),
                "force jumps by {jump} N at x = {x}"
            );
            assert!(c.force().x >= 0.0 && c.force().z >= 0.0);
            if prev.in_contact && !c.in_contact {
                lost_at = Some(x);
            }
            prev = c;
        }
        let lost_at = lost_at.expect("contact must be lost beyond the edge");
        // Lost where √((r − δ)² + (x − (0.5 − r))²) = r, i.e. 3 mm before the edge line.
        let expected = 0.5 - R + (R * R - (R - 1e-3) * (R - 1e-3)).sqrt();
        assert!(
            (lost_at - expected).abs() <= 2.0 * step,
            "lost at {lost_at}, expected {expected}"
        );
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = Table::try_new(TableParams {
            edge_radius: 0.0,
            ..TableParams::default()
        })
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid table.edge_radius[0] = 0: must be finite and positive"
        );
        let e = Table::try_new(TableParams {
            inward: Vector2::zeros(),
            ..TableParams::default()
        })
        .unwrap_err();
        assert!(e.to_string().starts_with("invalid table.inward[0] = 0"));
        let e = Table::try_new(TableParams {
            edge_point: Vector2::new(0.0, f64::NAN),
            ..TableParams::default()
        })
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("invalid table.edge_point[1] = NaN")
        );
    }
}
