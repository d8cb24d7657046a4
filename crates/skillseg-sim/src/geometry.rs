//! Signed distance fields of the objects a tool can touch, each with its contact material.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Contact properties of a surface.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Material {
    /// Hunt-Crossley stiffness `k` in `F = k·δ^1.5`, N/m^1.5.
    pub stiffness: f64,
    /// Hunt-Crossley dissipation `α` in `F = k·δ^1.5·(1 + 1.5·α·δ̇)`, s/m. High for the lossy
    /// silicone finger pads and hand-held tools.
    pub dissipation: f64,
    /// Kinetic Coulomb friction coefficient.
    pub mu_kinetic: f64,
    /// Static friction coefficient (≥ kinetic): breaking loose takes more than sliding.
    pub mu_static: f64,
}

impl Material {
    pub(crate) fn new(stiffness: f64, mu_kinetic: f64, static_ratio: f64) -> Self {
        Material {
            stiffness,
            dissipation: 10.0,
            mu_kinetic,
            mu_static: mu_kinetic * static_ratio,
        }
    }
}

/// A solid: a box or a vertical cylinder (a box with rounded vertical edges covers both), or a
/// block with a cylindrical hole.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub(crate) enum Solid {
    /// A box in `pose` with half extents `half_xy`, `half_z` whose vertical edges are rounded
    /// by `radius` (`half_xy = 0` gives a cylinder of that radius).
    Prism {
        pose: Isometry3<f64>,
        half_xy: Vector2<f64>,
        radius: f64,
        half_z: f64,
    },
    /// A square block whose top face is at the frame origin, with a hole of `radius` and
    /// `depth` along the frame's z axis; the hole's rim is rounded by `edge`.
    Holed {
        frame: Isometry3<f64>,
        half_size: f64,
        height: f64,
        radius: f64,
        depth: f64,
        edge: f64,
    },
}

/// A fixed solid with its material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Shape {
    pub solid: Solid,
    pub material: Material,
}

fn sign(v: f64) -> f64 {
    if v < 0.0 { -1.0 } else { 1.0 }
}

/// Distance and outward unit gradient of a 2-D rounded rectangle centred at the origin.
pub(crate) fn rounded_rect(
    p: Vector2<f64>,
    half: Vector2<f64>,
    radius: f64,
) -> (f64, Vector2<f64>) {
    let q = p.abs() - half;
    let outside = q.sup(&Vector2::zeros());
    let out_norm = outside.norm();
    if out_norm > 1e-12 {
        let g = Vector2::new(outside.x * sign(p.x), outside.y * sign(p.y)) / out_norm;
        (out_norm - radius, g)
    } else if q.x > q.y {
        (q.x - radius, Vector2::new(sign(p.x), 0.0))
    } else {
        (q.y - radius, Vector2::new(0.0, sign(p.y)))
    }
}

/// Combines the distances of an extrusion's 2-D profile and its height into the exact 3-D
/// distance with its gradient.
fn extrude(d_xy: f64, g_xy: Vector3<f64>, d_z: f64, g_z: Vector3<f64>) -> (f64, Vector3<f64>) {
    if d_xy > 0.0 && d_z > 0.0 {
        let d = (d_xy * d_xy + d_z * d_z).sqrt();
        (d, (g_xy * d_xy + g_z * d_z) / d)
    } else if d_xy > d_z {
        (d_xy, g_xy)
    } else {
        (d_z, g_z)
    }
}

impl Solid {
    /// A box centred at `center`, turned by `rotation`, with full sizes `size`.
    pub(crate) fn cuboid(
        center: Vector3<f64>,
        rotation: UnitQuaternion<f64>,
        size: Vector3<f64>,
    ) -> Self {
        Solid::Prism {
            pose: Isometry3::from_parts(Translation3::from(center), rotation),
            half_xy: Vector2::new(size.x / 2.0, size.y / 2.0),
            radius: 0.0,
            half_z: size.z / 2.0,
        }
    }

    /// A vertical cylinder standing on `base` with the given radius and height.
    pub(crate) fn cylinder(base: Vector3<f64>, radius: f64, height: f64) -> Self {
        Solid::Prism {
            pose: Isometry3::translation(base.x, base.y, base.z + height / 2.0),
            half_xy: Vector2::zeros(),
            radius,
            half_z: height / 2.0,
        }
    }

    /// Signed distance of world point `p` (negative inside) and the outward surface normal.
    pub(crate) fn distance(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match self {
            Solid::Prism {
                pose,
                half_xy,
                radius,
                half_z,
            } => {
                let local = pose.inverse_transform_vector(&(p - pose.translation.vector));
                let (d_xy, g2) = rounded_rect(local.xy(), *half_xy, *radius);
                let d_z = local.z.abs() - half_z;
                let (d, g) = extrude(
                    d_xy,
                    Vector3::new(g2.x, g2.y, 0.0),
                    d_z,
                    Vector3::new(0.0, 0.0, sign(local.z)),
                );
                (d, pose.rotation * g)
            }
            Solid::Holed {
                frame,
                half_size,
                height,
                radius,
                depth,
                edge,
            } => {
                let local = frame.inverse_transform_vector(&(p - frame.translation.vector));
                // Outer block.
                let (d_xy, g2) =
                    rounded_rect(local.xy(), Vector2::new(*half_size, *half_size), 0.0);
                let zc = local.z + height / 2.0;
                let (d_box, g_box) = extrude(
                    d_xy,
                    Vector3::new(g2.x, g2.y, 0.0),
                    zc.abs() - height / 2.0,
                    Vector3::new(0.0, 0.0, sign(zc)),
                );
                // The material around the hole in (ρ, z): {ρ ≥ R, z ≤ 0} with its rim rounded
                // by `edge`, united with the hole's floor {z ≤ -depth}.
                let rho = local.xy().norm();
                let e_rho = if rho > 1e-12 {
                    Vector3::new(local.x / rho, local.y / rho, 0.0)
                } else {
                    Vector3::x()
                };
                let q = Vector2::new(radius + edge - rho, local.z + edge);
                let outside = q.sup(&Vector2::zeros());
                let (d_rim, gq) = if outside.norm() > 1e-12 {
                    (outside.norm() - edge, outside / outside.norm())
                } else if q.x > q.y {
                    (q.x - edge, Vector2::new(1.0, 0.0))
                } else {
                    (q.y - edge, Vector2::new(0.0, 1.0))
                };
                let g_rim = -e_rho * gq.x + Vector3::z() * gq.y;
                let d_floor = local.z + depth;
                let (d_l, g_l) = if d_rim < d_floor {
                    (d_rim, g_rim)
                } else {
                    (d_floor, Vector3::z())
                };
                let (d, g) = if d_box > d_l {
                    (d_box, g_box)
                } else {
                    (d_l, g_l)
                };
                (d, frame.rotation * g)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_distance_and_normal() {
        let solid = Solid::cuboid(
            Vector3::zeros(),
            UnitQuaternion::identity(),
            Vector3::new(1.0, 1.0, 0.2),
        );
        let (d, n) = solid.distance(&Vector3::new(0.1, 0.0, 0.15));
        assert!((d - 0.05).abs() < 1e-12);
        assert!((n - Vector3::z()).norm() < 1e-12);
        let (d, _) = solid.distance(&Vector3::new(0.0, 0.0, 0.09));
        assert!(d < 0.0);
    }

    #[test]
    fn cylinder_side_normal_is_radial() {
        let solid = Solid::cylinder(Vector3::zeros(), 0.05, 0.1);
        let (d, n) = solid.distance(&Vector3::new(0.0, 0.07, 0.05));
        assert!((d - 0.02).abs() < 1e-12);
        assert!((n - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn hole_walls_push_towards_the_axis() {
        let solid = Solid::Holed {
            frame: Isometry3::identity(),
            half_size: 0.05,
            height: 0.05,
            radius: 0.01,
            depth: 0.03,
            edge: 0.0005,
        };
        // On the top face away from the hole.
        let (d, n) = solid.distance(&Vector3::new(0.03, 0.0, 0.001));
        assert!((d - 0.001).abs() < 1e-9 && (n - Vector3::z()).norm() < 1e-9);
        // Inside the hole near the wall at +x: the wall's normal points to -x.
        let (d, n) = solid.distance(&Vector3::new(0.0095, 0.0, -0.01));
        assert!((d - 0.0005).abs() < 1e-9, "{d}");
        assert!((n + Vector3::x()).norm() < 1e-9);
        // Above the floor of the hole.
        let (d, n) = solid.distance(&Vector3::new(0.0, 0.0, -0.029));
        assert!((d - 0.001).abs() < 1e-9 && (n - Vector3::z()).norm() < 1e-9);
    }
}
