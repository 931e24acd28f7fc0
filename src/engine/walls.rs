//! Rigid walls: axis-aligned planes (2D: lines), optionally bounded, with prescribed velocity or a
//! stress servo. Axis-aligned is all the paper's boxes need; it keeps the contact test one
//! subtraction.

use crate::dim::{Dim, Linear};

#[derive(Clone, Debug)]
pub struct Wall<D: Dim> {
    pub name: String,
    /// The axis the wall's normal lies along.
    pub axis: usize,
    /// +1 when the normal (pointing into the sample) is +axis, -1 when it is -axis.
    pub sign: f64,
    /// A point of the plane; `bounds` are measured from it and move with it.
    pub origin: D::Vec,
    pub velocity: D::Vec,
    /// Extent along every other axis k: origin[k] + lo ..= origin[k] + hi. None: infinite.
    pub bounds: Option<[(f64, f64); 3]>,
    /// Total force exerted on the wall by the particles, summed every step.
    pub force: D::Vec,
    /// Sum of normal stiffnesses of the wall's touching contacts (for the servo gain).
    pub stiffness_sum: f64,
    pub contacts: usize,
}

impl<D: Dim> Wall<D> {
    pub fn plane(name: &str, axis: usize, sign: f64, position: f64) -> Self {
        let mut origin = D::Vec::ZERO;
        *origin.comp_mut(axis) = position;
        Wall {
            name: name.into(),
            axis,
            sign,
            origin,
            velocity: D::Vec::ZERO,
            bounds: None,
            force: D::Vec::ZERO,
            stiffness_sum: 0.0,
            contacts: 0,
        }
    }
    pub fn normal(&self) -> D::Vec {
        D::unit(self.axis) * self.sign
    }
    pub fn position(&self) -> f64 {
        self.origin.comp(self.axis)
    }
    /// Signed distance of a point from the plane, positive on the sample side.
    #[inline]
    pub fn height(&self, x: D::Vec) -> f64 {
        self.sign * (x.comp(self.axis) - self.origin.comp(self.axis))
    }
    /// Whether the projection of `x` falls within the wall's extent (grown by `margin`).
    #[inline]
    pub fn covers(&self, x: D::Vec, margin: f64) -> bool {
        match &self.bounds {
            None => true,
            Some(b) => (0..D::D).filter(|&k| k != self.axis).all(|k| {
                let t = x.comp(k) - self.origin.comp(k);
                t >= b[k].0 - margin && t <= b[k].1 + margin
            }),
        }
    }
    /// Contact with a particle at `x` of radius `r`: (unit normal from the wall to the particle,
    /// overlap, distance from the contact point to the centre = lever arm). An unbounded wall is a
    /// one-sided plane (a centre pushed behind it is still pushed back to the sample side). A
    /// bounded wall is a finite segment (2D) or rectangle (3D), two-sided, whose ends and edges
    /// touch too: the contact point is the nearest point of the wall. Without the ends, a
    /// particle straddling the shear box's split would meet a sliding flange edge-on with an
    /// overlap of nearly its radius.
    /// The plane's case is inlined into the wall passes' loops; the bounded case stays a call.
    #[inline(always)]
    pub fn touch(&self, x: D::Vec, r: f64) -> Option<(D::Vec, f64, f64)> {
        match &self.bounds {
            None => {
                let h = self.height(x);
                (h < r).then(|| (self.normal(), r - h, h))
            }
            Some(_) => self.touch_bounded(x, r),
        }
    }

    #[inline(never)]
    fn touch_bounded(&self, x: D::Vec, r: f64) -> Option<(D::Vec, f64, f64)> {
        let d = x - self.nearest(x);
        let dist = d.norm();
        if dist >= r {
            return None;
        }
        let n = if dist > 0.0 { d * (1.0 / dist) } else { self.normal() };
        Some((n, r - dist, dist))
    }

    /// Whether a particle at `x` of radius `r` could touch the wall before moving `skin`.
    #[inline]
    pub fn within_reach(&self, x: D::Vec, r: f64, skin: f64) -> bool {
        match &self.bounds {
            None => {
                let h = self.height(x);
                h < r + skin && h > -r
            }
            Some(_) => (x - self.nearest(x)).norm() < r + skin,
        }
    }

    /// The point of the (bounded) wall nearest to `x`.
    #[inline]
    fn nearest(&self, x: D::Vec) -> D::Vec {
        let mut q = x;
        *q.comp_mut(self.axis) = self.origin.comp(self.axis);
        if let Some(b) = &self.bounds {
            for k in (0..D::D).filter(|&k| k != self.axis) {
                let o = self.origin.comp(k);
                *q.comp_mut(k) = x.comp(k).clamp(o + b[k].0, o + b[k].1);
            }
        }
        q
    }

    /// Normal stress the particles exert on the wall, for a wall of area `area`.
    pub fn normal_stress(&self, area: f64) -> f64 {
        -D::dot(self.force, self.normal()) / area
    }
}

/// PFC-style stress servo on one wall: v = G (sigma_measured - sigma_target) towards the sample,
/// G = gain A / (sum_k kn dt), so that one step closes `gain` of the stress error; at most v_max.
#[derive(Clone, Copy, Debug)]
pub struct Servo {
    pub wall: usize,
    pub target: f64,
    pub area: f64,
    pub gain: f64,
    pub v_max: f64,
}

impl Servo {
    /// The wall velocity along its normal (positive: into the sample) for the measured state.
    pub fn normal_speed<D: Dim>(&self, wall: &Wall<D>, dt: f64) -> f64 {
        let stress = wall.normal_stress(self.area);
        let v = if wall.stiffness_sum > 0.0 {
            self.gain * self.area / (wall.stiffness_sum * dt) * (self.target - stress)
        } else {
            self.v_max
        };
        v.clamp(-self.v_max, self.v_max)
    }
}

/// Watches the servo's commanded speed for the signature of a gain past its stability limit: the
/// wall reversing direction at nearly every step at a good fraction of its top speed. (Settling
/// under a stable servo reverses too, but slowly or at tiny speeds near equilibrium.)
#[derive(Clone, Copy, Debug, Default)]
pub struct ServoWatch {
    last: f64,
    /// One bit per recent step: set when the wall reversed at over a tenth of v_max.
    reversals: u64,
}

impl ServoWatch {
    /// Steps looked back over, and how many of them may be fast reversals before it is an oscillation.
    pub const WINDOW: u32 = 64;
    pub const LIMIT: u32 = 48;

    /// Record the speed `v` commanded this step; returns the number of fast reversals in the
    /// window when it exceeds LIMIT (an oscillation), else None.
    pub fn update(&mut self, v: f64, v_max: f64) -> Option<u32> {
        let fast = v * self.last < 0.0 && v.abs() > 0.1 * v_max;
        self.reversals = (self.reversals << 1) | fast as u64;
        self.last = v;
        let n = self.reversals.count_ones();
        (n > Self::LIMIT).then_some(n)
    }
}
