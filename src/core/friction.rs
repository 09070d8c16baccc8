//! Coulomb friction, the one form μ travels in once it has been checked.

/// Largest friction coefficient accepted: the cone's half-angle is then 90° − 1e-6 rad; beyond about
/// 1e15 the exact-cone programme fails outright (closure false while ε > 0).
pub const MAX_MU: f64 = 1e6;

/// A friction coefficient that is not a number in (0, [`MAX_MU`]].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("friction coefficient must be a number > 0 and <= {MAX_MU:e}, got {0}")]
pub struct BadFriction(pub f64);

/// Coulomb friction: μ and the cone half-angle α = atan μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// The friction coefficient μ.
    pub mu: f64,
    /// The cone half-angle α = atan μ, in radians.
    pub alpha: f64,
    /// sin α.
    pub sin_alpha: f64,
    /// cos α.
    pub cos_alpha: f64,
}

impl Friction {
    /// The friction of coefficient μ, which must be a number in (0, [`MAX_MU`]].
    ///
    /// ```
    /// let f = quadgrasp::Friction::new(1.0)?;
    /// assert!((f.alpha - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    /// assert!(quadgrasp::Friction::new(-1.0).is_err());
    /// # Ok::<(), quadgrasp::core::BadFriction>(())
    /// ```
    pub fn new(mu: f64) -> Result<Friction, BadFriction> {
        if !(mu.is_finite() && mu > 0.0 && mu <= MAX_MU) {
            return Err(BadFriction(mu));
        }
        let alpha = mu.atan();
        Ok(Friction {
            mu,
            alpha,
            sin_alpha: alpha.sin(),
            cos_alpha: alpha.cos(),
        })
    }
}
