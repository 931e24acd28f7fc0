//! The linear law's stiffness rules: how the normal and shear contact stiffnesses follow from
//! the two bodies in contact (PFC2D's particle springs in series, the paper's PFC3D 4 Ec R), and
//! the radius a wall counts as.

/// The radius a wall is given in a contact: a flat wall is a sphere of infinite radius, so the
/// reduced radius r1 r2 / (r1 + r2) of a particle-wall contact is the particle's.
pub const WALL_RADIUS: f64 = f64::INFINITY;

/// How normal and shear contact stiffnesses follow from the two bodies in contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StiffnessRule {
    /// PFC2D linear model: each particle has kn, ks; a contact combines them in series,
    /// k = k1 k2 / (k1 + k2). Walls have their own kn, ks, combined the same way.
    Particle { kn: f64, ks: f64, wall_kn: f64, wall_ks: f64 },
    /// The paper's PFC3D rule: contact kn = 4 Ec R, R the smaller radius of the two (a wall
    /// counts as infinitely large, so R is the particle's); ks = kn / ratio.
    ContactModulus { ec: f64, kn_ks_ratio: f64 },
}

/// A pair's normal stiffness as the frictionless kernels take it: a constant (the particle rule's
/// kn / 2, two springs in series) or a factor of the smaller radius (the contact-modulus rule's
/// 4 Ec). `kn = k` or `c * r_min`: the arithmetic of [`StiffnessRule::pair`], the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PairNormal {
    Constant(f64),
    PerRadius(f64),
}

impl StiffnessRule {
    /// The constants of the pair normal stiffness, decided once per pass (the kernels' input).
    #[inline]
    pub fn pair_normal(&self) -> PairNormal {
        match *self {
            StiffnessRule::Particle { kn, .. } => PairNormal::Constant(0.5 * kn),
            StiffnessRule::ContactModulus { ec, .. } => PairNormal::PerRadius(4.0 * ec),
        }
    }

    #[inline]
    pub fn pair(&self, ri: f64, rj: f64) -> (f64, f64) {
        match *self {
            StiffnessRule::Particle { kn, ks, .. } => (0.5 * kn, 0.5 * ks),
            StiffnessRule::ContactModulus { ec, kn_ks_ratio } => {
                let kn = 4.0 * ec * ri.min(rj);
                (kn, kn / kn_ks_ratio)
            }
        }
    }
    #[inline]
    pub fn wall(&self, r: f64) -> (f64, f64) {
        match *self {
            StiffnessRule::Particle { kn, ks, wall_kn, wall_ks } => {
                (kn * wall_kn / (kn + wall_kn), ks * wall_ks / (ks + wall_ks))
            }
            StiffnessRule::ContactModulus { ec, kn_ks_ratio } => {
                let kn = 4.0 * ec * r;
                (kn, kn / kn_ks_ratio)
            }
        }
    }
    /// A pair's stiffness, or a wall's when `rj` is [`WALL_RADIUS`].
    #[inline]
    pub fn contact(&self, ri: f64, rj: f64) -> (f64, f64) {
        if rj == WALL_RADIUS {
            self.wall(ri)
        } else {
            self.pair(ri, rj)
        }
    }
}
