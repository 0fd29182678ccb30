//! Scalar recursive least squares with forgetting (paper eq. 4–5).

/// Which covariance update the RLS uses.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RlsVariant {
    /// Eq. 5 as printed: `P(t) = P(t−1)/λ·(1 − K·Φ) + c·(Y − Φ·θ(t))²`. The last term (c = 1000 in
    /// the paper) is not standard RLS: it boosts the covariance whenever the a-posteriori residual
    /// is non-zero, which makes the estimate nearly dead-beat.
    #[default]
    Paper,
    /// Textbook exponentially weighted RLS: `P(t) = P(t−1)/λ·(1 − K·Φ)`.
    Standard,
}

impl RlsVariant {
    /// The name used in files and on the command line: `paper` or `standard`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Standard => "standard",
        }
    }

    /// Parses [`RlsVariant::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Self::Paper),
            "standard" => Some(Self::Standard),
            _ => None,
        }
    }
}

/// Upper bound on the covariance, so that the paper variant's boost cannot overflow. With Φ ≈ 750
/// any P above ~1 already gives a gain K = 1/Φ to 1e-6, so the cap changes no result.
const MAX_COVARIANCE: f64 = 1.0e6;

/// Scalar RLS estimator of the friction coefficient θ = µx.
///
/// # Model
///
/// Regression model `Y = Φ·θ + ε` (eq. 4) with, for the wheel of eq. 3,
/// `Y = (ω(t) − ω(t−1))/tm + PB(t)·KB/Iw` and `Φ = Fz·re/Iw`. Update (eq. 5):
///
/// ```text
/// K    = P(t−1)·Φ / (λ + Φ·P(t−1)·Φ)
/// θ(t) = θ(t−1) + K·(Y − Φ·θ(t−1))
/// P(t) = P(t−1)/λ·(1 − K·Φ) [+ c·(Y − Φ·θ(t))²   (paper variant only)]
/// ```
///
/// with λ = 0.9, θ(0) = 0, P(0) = 10 and c = 1000 in the paper.
///
/// # Examples
///
/// ```
/// use absbench_control::estimate::{Rls, RlsVariant};
/// let mut rls = Rls::new(RlsVariant::Standard, 0.9, 10.0, 1000.0);
/// for _ in 0..50 {
///     rls.update(0.8 * 750.0, 750.0);
/// }
/// assert!((rls.theta() - 0.8).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rls {
    variant: RlsVariant,
    forgetting: f64,
    initial_covariance: f64,
    covariance_boost: f64,
    theta: f64,
    covariance: f64,
}

impl Rls {
    /// A new estimator with θ(0) = 0 and P(0) = `initial_covariance`.
    ///
    /// `forgetting` is λ ∈ (0, 1]; `covariance_boost` is the paper variant's c (ignored by
    /// [`RlsVariant::Standard`]). The caller validates the values (see
    /// [`crate::PaperFuzzyParams::validate`]).
    #[must_use]
    pub fn new(
        variant: RlsVariant,
        forgetting: f64,
        initial_covariance: f64,
        covariance_boost: f64,
    ) -> Self {
        Self {
            variant,
            forgetting,
            initial_covariance,
            covariance_boost,
            theta: 0.0,
            covariance: initial_covariance,
        }
    }

    /// One update with measurement `y` and regressor `phi` (eq. 5). Returns the new θ.
    ///
    /// Non-finite inputs are ignored (the state is kept). If the state itself went non-finite, it
    /// is reset to θ = 0, P = P(0) and `true` is returned by [`Rls::update_checked`].
    pub fn update(&mut self, y: f64, phi: f64) -> f64 {
        self.update_checked(y, phi);
        self.theta
    }

    /// As [`Rls::update`], but returns whether the state had to be reset because it went
    /// non-finite.
    pub fn update_checked(&mut self, y: f64, phi: f64) -> bool {
        if !(y.is_finite() && phi.is_finite()) {
            return false;
        }
        let p = self.covariance;
        let gain = p * phi / (self.forgetting + phi * p * phi);
        let theta = self.theta + gain * (y - phi * self.theta);
        let mut cov = p / self.forgetting * (1.0 - gain * phi);
        if self.variant == RlsVariant::Paper {
            let residual = y - phi * theta;
            cov += self.covariance_boost * residual * residual;
        }
        if theta.is_finite() && cov.is_finite() {
            self.theta = theta;
            self.covariance = cov.clamp(0.0, MAX_COVARIANCE);
            false
        } else {
            self.reset();
            true
        }
    }

    /// The current estimate θ = µ̂ (unclamped).
    #[must_use]
    pub fn theta(&self) -> f64 {
        self.theta
    }

    /// The current covariance P.
    #[must_use]
    pub fn covariance(&self) -> f64 {
        self.covariance
    }

    /// The covariance variant in use.
    #[must_use]
    pub fn variant(&self) -> RlsVariant {
        self.variant
    }

    /// Back to θ = 0, P = P(0).
    pub fn reset(&mut self) {
        self.theta = 0.0;
        self.covariance = self.initial_covariance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_is_dead_beat() {
        // P(0) = 10, Φ ≈ 747: K·Φ = 1 − λ/(λ + Φ²P) ≈ 1 − 1.6e-7.
        let mut rls = Rls::new(RlsVariant::Standard, 0.9, 10.0, 1000.0);
        let phi = 3200.0 * 0.28 / 1.2;
        rls.update(0.5 * phi, phi);
        approx::assert_abs_diff_eq!(rls.theta(), 0.5, epsilon = 1e-6);
    }

    #[test]
    fn paper_variant_boosts_covariance_on_residual() {
        let phi = 700.0;
        let mut paper = Rls::new(RlsVariant::Paper, 0.9, 10.0, 1000.0);
        let mut standard = Rls::new(RlsVariant::Standard, 0.9, 10.0, 1000.0);
        for _ in 0..20 {
            paper.update(0.3 * phi, phi);
            standard.update(0.3 * phi, phi);
        }
        // A step in µ: the paper variant re-converges in one or two samples, the standard one
        // needs several time constants 1/(1 − λ).
        paper.update(0.9 * phi, phi);
        standard.update(0.9 * phi, phi);
        paper.update(0.9 * phi, phi);
        standard.update(0.9 * phi, phi);
        assert!((paper.theta() - 0.9).abs() < 1e-3, "{}", paper.theta());
        assert!(
            (standard.theta() - 0.9).abs() > 1e-2,
            "{}",
            standard.theta()
        );
        assert!(paper.covariance() > standard.covariance());
    }

    #[test]
    fn non_finite_input_keeps_state() {
        let mut rls = Rls::new(RlsVariant::Paper, 0.9, 10.0, 1000.0);
        rls.update(300.0, 600.0);
        let before = rls;
        rls.update(f64::NAN, 600.0);
        rls.update(300.0, f64::INFINITY);
        assert_eq!(rls, before);
    }

    #[test]
    fn names_round_trip() {
        for v in [RlsVariant::Paper, RlsVariant::Standard] {
            assert_eq!(RlsVariant::from_name(v.name()), Some(v));
        }
        assert_eq!(RlsVariant::from_name("kalman"), None);
    }
}
