//! The spatial dimension as a type parameter.
//!
//! One core, generic over `D: Dim`, runs disks (`D2`) and spheres (`D3`), in the spirit of
//! rapier/parry's single source. Everything that differs between 2D and 3D lives here: the vector
//! and spin types, cross products, the measure of a ball and of a ball-ball intersection.

use glam::{DVec2, DVec3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Operations shared by vectors and spins (a scalar in 2D, a vector in 3D).
pub trait Linear:
    Copy
    + Send
    + Sync
    + Debug
    + Default
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
    + 'static
{
    const ZERO: Self;
    /// Number of scalar components.
    const N: usize;
    fn comp(&self, k: usize) -> f64;
    fn comp_mut(&mut self, k: usize) -> &mut f64;
    fn norm_sq(&self) -> f64;
    fn norm(&self) -> f64 {
        self.norm_sq().sqrt()
    }
    fn all_finite(&self) -> bool;
    /// Apply `f` to each component (used by PFC's per-component local damping).
    fn map2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self;
}

impl Linear for f64 {
    const ZERO: Self = 0.0;
    const N: usize = 1;
    #[inline]
    fn comp(&self, _k: usize) -> f64 {
        *self
    }
    #[inline]
    fn comp_mut(&mut self, _k: usize) -> &mut f64 {
        self
    }
    #[inline]
    fn norm_sq(&self) -> f64 {
        self * self
    }
    #[inline]
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn map2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        f(self, o)
    }
}

impl Linear for DVec2 {
    const ZERO: Self = DVec2::ZERO;
    const N: usize = 2;
    #[inline]
    fn comp(&self, k: usize) -> f64 {
        self[k]
    }
    #[inline]
    fn comp_mut(&mut self, k: usize) -> &mut f64 {
        &mut self[k]
    }
    #[inline]
    fn norm_sq(&self) -> f64 {
        self.length_squared()
    }
    #[inline]
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn map2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        DVec2::new(f(self.x, o.x), f(self.y, o.y))
    }
}

impl Linear for DVec3 {
    const ZERO: Self = DVec3::ZERO;
    const N: usize = 3;
    #[inline]
    fn comp(&self, k: usize) -> f64 {
        self[k]
    }
    #[inline]
    fn comp_mut(&mut self, k: usize) -> &mut f64 {
        &mut self[k]
    }
    #[inline]
    fn norm_sq(&self) -> f64 {
        self.length_squared()
    }
    #[inline]
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn map2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        DVec3::new(f(self.x, o.x), f(self.y, o.y), f(self.z, o.z))
    }
}

/// A spatial dimension: 2 (disks in the xy plane, gravity along -y) or 3 (spheres, gravity along
/// -z). The vertical axis is always the last one.
pub trait Dim: Copy + Send + Sync + Debug + Default + 'static {
    const D: usize;
    type Vec: Linear;
    /// Angular velocity / torque: a scalar (about z) in 2D, a vector in 3D.
    type Spin: Linear;

    fn dot(a: Self::Vec, b: Self::Vec) -> f64;
    /// Torque of force `f` applied at lever arm `r`: r x f.
    fn torque(r: Self::Vec, f: Self::Vec) -> Self::Spin;
    /// Velocity of a point at lever arm `r` on a body spinning at `w`: w x r.
    fn spin_cross(w: Self::Spin, r: Self::Vec) -> Self::Vec;
    fn unit(axis: usize) -> Self::Vec;
    fn from_slice(c: &[f64]) -> Self::Vec;

    /// Measure (area / volume) of a ball of radius r.
    fn ball_measure(r: f64) -> f64;
    /// Measure of the intersection of two balls of radii r1, r2 with centres d apart (exact).
    fn ball_intersection(r1: f64, r2: f64, d: f64) -> f64;
    /// Name used in files and messages.
    const NAME: &'static str;

    /// The vectors as glam's `DVec3`, for the kernels written for spheres only (None in 2D).
    fn as_spheres(_v: &[Self::Vec]) -> Option<&[DVec3]> {
        None
    }
    fn as_spheres_mut(_v: &mut [Self::Vec]) -> Option<&mut [DVec3]> {
        None
    }
    /// The vectors as glam's `DVec2`, for the kernels written for disks only (None in 3D).
    fn as_disks(_v: &[Self::Vec]) -> Option<&[DVec2]> {
        None
    }
    fn as_disks_mut(_v: &mut [Self::Vec]) -> Option<&mut [DVec2]> {
        None
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct D2;
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct D3;

impl Dim for D2 {
    fn as_disks(v: &[DVec2]) -> Option<&[DVec2]> {
        Some(v)
    }
    fn as_disks_mut(v: &mut [DVec2]) -> Option<&mut [DVec2]> {
        Some(v)
    }
    const D: usize = 2;
    const NAME: &'static str = "2D";
    type Vec = DVec2;
    type Spin = f64;
    #[inline]
    fn dot(a: DVec2, b: DVec2) -> f64 {
        a.dot(b)
    }
    #[inline]
    fn torque(r: DVec2, f: DVec2) -> f64 {
        r.perp_dot(f)
    }
    #[inline]
    fn spin_cross(w: f64, r: DVec2) -> DVec2 {
        DVec2::new(-w * r.y, w * r.x)
    }
    fn unit(axis: usize) -> DVec2 {
        let mut v = DVec2::ZERO;
        v[axis] = 1.0;
        v
    }
    fn from_slice(c: &[f64]) -> DVec2 {
        DVec2::new(c[0], c[1])
    }
    fn ball_measure(r: f64) -> f64 {
        std::f64::consts::PI * r * r
    }
    fn ball_intersection(r1: f64, r2: f64, d: f64) -> f64 {
        circle_circle_area(r1, r2, d)
    }
}

impl Dim for D3 {
    fn as_spheres(v: &[DVec3]) -> Option<&[DVec3]> {
        Some(v)
    }
    fn as_spheres_mut(v: &mut [DVec3]) -> Option<&mut [DVec3]> {
        Some(v)
    }
    const D: usize = 3;
    const NAME: &'static str = "3D";
    type Vec = DVec3;
    type Spin = DVec3;
    #[inline]
    fn dot(a: DVec3, b: DVec3) -> f64 {
        a.dot(b)
    }
    #[inline]
    fn torque(r: DVec3, f: DVec3) -> DVec3 {
        r.cross(f)
    }
    #[inline]
    fn spin_cross(w: DVec3, r: DVec3) -> DVec3 {
        w.cross(r)
    }
    fn unit(axis: usize) -> DVec3 {
        let mut v = DVec3::ZERO;
        v[axis] = 1.0;
        v
    }
    fn from_slice(c: &[f64]) -> DVec3 {
        DVec3::new(c[0], c[1], c[2])
    }
    fn ball_measure(r: f64) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }
    fn ball_intersection(r1: f64, r2: f64, d: f64) -> f64 {
        sphere_sphere_volume(r1, r2, d)
    }
}

/// Exact area of the intersection of two circles (radii r1, r2, centre distance d).
pub fn circle_circle_area(r1: f64, r2: f64, d: f64) -> f64 {
    use std::f64::consts::PI;
    if d >= r1 + r2 {
        return 0.0;
    }
    let (rs, rl) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
    if d <= rl - rs {
        return PI * rs * rs;
    }
    // Two circular segments; clamp the acos arguments against round-off.
    let a1 = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1)).clamp(-1.0, 1.0).acos();
    let a2 = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2)).clamp(-1.0, 1.0).acos();
    let k = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2);
    r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * k.max(0.0).sqrt()
}

/// Exact volume of the intersection (lens) of two spheres (radii r1, r2, centre distance d).
pub fn sphere_sphere_volume(r1: f64, r2: f64, d: f64) -> f64 {
    use std::f64::consts::PI;
    if d >= r1 + r2 {
        return 0.0;
    }
    let (rs, rl) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
    if d <= rl - rs {
        return 4.0 / 3.0 * PI * rs * rs * rs;
    }
    let s = r1 + r2 - d;
    PI * s * s * (d * d + 2.0 * d * (r1 + r2) - 3.0 * (r1 - r2) * (r1 - r2)) / (12.0 * d)
}

/// Run `$body` with the type `$D` bound to the dimension `$dim` names: D2 for 2, D3 otherwise
/// (a scene's validation refuses any other number). The one place a runtime `dim` becomes a type.
#[macro_export]
macro_rules! with_dim {
    ($dim:expr, $D:ident => $body:expr) => {
        match $dim {
            2 => {
                type $D = $crate::dim::D2;
                $body
            }
            _ => {
                type $D = $crate::dim::D3;
                $body
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn circle_intersection_limits_and_half_overlap() {
        assert_eq!(circle_circle_area(1.0, 1.0, 2.0), 0.0);
        assert_relative_eq!(circle_circle_area(1.0, 3.0, 1.5), PI, epsilon = 1e-14);
        // Two unit circles at distance 1: 2 pi/3 - sqrt(3)/2.
        assert_relative_eq!(
            circle_circle_area(1.0, 1.0, 1.0),
            2.0 * PI / 3.0 - 3f64.sqrt() / 2.0,
            epsilon = 1e-14
        );
        // Continuity at tangency from inside.
        let a = circle_circle_area(1.0, 2.0, 1.0 + 1e-9);
        assert_relative_eq!(a, PI, epsilon = 1e-6);
    }

    #[test]
    fn sphere_intersection_limits() {
        assert_eq!(sphere_sphere_volume(1.0, 1.0, 2.0), 0.0);
        assert_relative_eq!(sphere_sphere_volume(1.0, 3.0, 1.0), 4.0 / 3.0 * PI, epsilon = 1e-13);
        // Two unit spheres at distance 1: lens = 5 pi / 12.
        assert_relative_eq!(sphere_sphere_volume(1.0, 1.0, 1.0), 5.0 * PI / 12.0, epsilon = 1e-14);
        let v = sphere_sphere_volume(1.0, 2.0, 1.0 + 1e-9);
        assert_relative_eq!(v, 4.0 / 3.0 * PI, epsilon = 1e-6);
    }

    #[test]
    fn cross_products_agree_2d_3d() {
        let r2 = DVec2::new(0.3, -0.7);
        let f2 = DVec2::new(1.1, 0.4);
        let t3 = D3::torque(r2.extend(0.0), f2.extend(0.0));
        assert_relative_eq!(D2::torque(r2, f2), t3.z, epsilon = 1e-15);
        let v2 = D2::spin_cross(2.0, r2);
        let v3 = D3::spin_cross(DVec3::new(0.0, 0.0, 2.0), r2.extend(0.0));
        assert_relative_eq!(v2.x, v3.x);
        assert_relative_eq!(v2.y, v3.y);
    }
}

