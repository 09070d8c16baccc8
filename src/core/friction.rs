//! Coulomb friction, the one form μ travels in once it has been checked.

/// Coulomb friction: μ and the cone half-angle α = atan μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    pub mu: f64,
    pub alpha: f64,
    pub sin_alpha: f64,
    pub cos_alpha: f64,
}

impl Friction {
    /// `None` unless μ is finite and positive.
    pub fn new(mu: f64) -> Option<Friction> {
        if !(mu.is_finite() && mu > 0.0) {
            return None;
        }
        let alpha = mu.atan();
        Some(Friction {
            mu,
            alpha,
            sin_alpha: alpha.sin(),
            cos_alpha: alpha.cos(),
        })
    }
}
