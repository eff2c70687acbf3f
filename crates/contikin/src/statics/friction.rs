//! Tendon friction: Coulomb friction between each tendon and its guides, with continuous
//! routing (Kato et al. 2014; the capstan law in the rod's statics).
//!
//! A tendon pressed onto its guides with normal force N per length rubs with friction μ·N.
//! Where it slides in (its servo pulling) the tension falls from the servo end, where it
//! slides out (let go) it rises: dτ/dψ = −σ·μ·τ, σ = +1 pulled, −1 let out, with ψ the
//! tendon's wrap angle, its accumulated turning from the servo end (rad). Sliding from rest
//! therefore gives τ(ψ) = τ₀·e^(−μψ), the capstan law.
//!
//! History: where a tendon does not slide it sticks and keeps its tension. A servo that
//! reverses sends the reversal inward from the servo end: the new sliding stretch meets the
//! old profile at the first wrap angle where they agree, and beyond it the old profile stays
//! (a pull: τ = max(τ_old, τ₀·e^(−μψ)); a release: τ = min(τ_old, τ₀·e^(+μψ))). The profile is
//! so piecewise exponential in ψ, its breakpoints the reversals not yet wiped out: what a
//! [`TensionProfile`] keeps from one solve to the next.
//!
//! Simplifications, stated:
//! - A stuck stretch keeps its tension as a function of its wrap angle ψ, not of its material
//!   point. The two agree while a stuck stretch's turning does not change (the quasi-static
//!   capstan on a fixed path), and differ by the change of ψ along it otherwise.
//! - Stick and slip are decided per tendon by its servo-end tension's change since the last
//!   solve (up: pulled, down: let out), not by the tendon's stretch.
//! - Where a tendon runs on into the next segment its direction jumps with the strains; as the
//!   statics exert no point force on the disk for that jump, no friction acts there either (ψ is
//!   continuous).
//! - At most [`MAX_REVERSALS`] reversals are kept per tendon; the oldest (innermost) go first.
//! - A solve with no previous one starts from a tendon pulled from rest.

use crate::MAX_TENDONS;

/// The most friction coefficient a tendon takes (dimensionless): PTFE on steel is about 0.05,
/// steel on steel 0.2–0.6; past 2 the tension is gone after a quarter turn.
pub const MAX_FRICTION_COEFFICIENT: f64 = 2.0;

/// The most reversals a [`TensionProfile`] remembers.
pub const MAX_REVERSALS: usize = 8;

/// One tendon's tension along its length, as a function of its wrap angle ψ (rad) from the
/// servo end: τ(ψ) = τ₀·e^(L(ψ)), with L piecewise linear of slope ∓μ, flipping at each
/// remembered reversal.
///
/// # Examples
/// ```
/// use contikin::TensionProfile;
/// // Pulled to 4 N from rest with μ = 0.2: the capstan law.
/// let pulled = TensionProfile::next(None, 4.0, 0.2);
/// assert!((pulled.tension_n(1.0) - 4.0 * (-0.2f64).exp()).abs() < 1e-12);
/// // Let back out to 3 N: the release travels in from the servo end and meets the old
/// // profile where 3·e^(0.2ψ) = 4·e^(−0.2ψ), at ψ = ln(4/3)/0.4; beyond, the old tension stays.
/// let released = TensionProfile::next(Some(&pulled), 3.0, 0.2);
/// let meet = (4.0f64 / 3.0).ln() / 0.4;
/// assert!((released.reversals()[0] - meet).abs() < 1e-12);
/// assert!((released.tension_n(2.0) - pulled.tension_n(2.0)).abs() < 1e-12);
/// assert!(released.tension_n(0.5) < pulled.tension_n(0.5));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TensionProfile {
    /// The tension at the servo end (N).
    servo_end_n: f64,
    /// The friction coefficient μ.
    mu: f64,
    /// Whether the first stretch from the servo end was pulled in (its tension falling).
    pulled_first: bool,
    /// The wrap angles (rad, increasing) where the sliding direction flips.
    reversals: heapless::Vec<f64, MAX_REVERSALS>,
    /// The tendon's wrap angle where it is tied, in the solve that left this profile (rad; 0
    /// before one).
    wrap_rad: f64,
}

impl TensionProfile {
    /// The profile after the servo end goes to `servo_end_n` (N) from `previous` (`None`:
    /// from rest, pulled), friction coefficient `mu`: slides from the servo end until it
    /// meets the previous profile, which stays beyond. With μ = 0 the tension is
    /// `servo_end_n` everywhere; a zero (slack) tendon carries nothing anywhere, and a
    /// negative tension (an active-set trial of displacement control) is taken as constant.
    pub fn next(previous: Option<&Self>, servo_end_n: f64, mu: f64) -> Self {
        let constant = Self {
            servo_end_n,
            mu,
            pulled_first: true,
            reversals: heapless::Vec::new(),
            wrap_rad: previous.map_or(0.0, |p| p.wrap_rad),
        };
        if mu == 0.0 || servo_end_n <= 0.0 {
            return constant;
        }
        let Some(prev) = previous.filter(|p| p.servo_end_n > 0.0 && p.mu == mu) else {
            return constant;
        };
        if servo_end_n == prev.servo_end_n {
            return prev.clone();
        }
        let pulled = servo_end_n > prev.servo_end_n;
        // ln τ of the new sliding stretch: ln τ₀ ∓ μψ; the gap to the old one, D(ψ) =
        // ln τ_old(ψ) − ln τ_new(ψ), starts on the wrong side (negative for a pull, positive
        // for a release) and closes at 2μ along each old piece that slides the other way.
        let line_slope = if pulled { -mu } else { mu };
        let mut gap = libm::log(prev.servo_end_n / servo_end_n);
        let mut from = 0.0;
        let mut slope = prev.first_slope();
        let mut meet = None;
        for end in prev
            .reversals
            .iter()
            .copied()
            .map(Some)
            .chain(core::iter::once(None))
        {
            let closing = slope - line_slope;
            // Closing when the gap's sign is opposite to its rate.
            if closing != 0.0 && (gap < 0.0) == (closing > 0.0) {
                let at = from - gap / closing;
                if end.is_none_or(|e| at < e) {
                    meet = Some(at);
                    break;
                }
            }
            if let Some(e) = end {
                gap += closing * (e - from);
                from = e;
                slope = -slope;
            }
        }
        let mut out = Self {
            pulled_first: pulled,
            ..constant
        };
        if let Some(at) = meet {
            // The old reversals past the meeting point stay; the oldest go first when full.
            let _ = out.reversals.push(at);
            for &r in prev.reversals.iter().filter(|&&r| r > at) {
                if out.reversals.push(r).is_err() {
                    break;
                }
            }
        }
        out
    }

    /// The slope of ln τ on the first stretch: −μ pulled, +μ let out.
    fn first_slope(&self) -> f64 {
        if self.pulled_first { -self.mu } else { self.mu }
    }

    /// The tension (N) at wrap angle `psi_rad` from the servo end, and its rate dτ/dψ (N/rad).
    pub fn tension_and_rate(&self, psi_rad: f64) -> (f64, f64) {
        self.on_piece(self.piece_at(psi_rad), psi_rad)
    }

    /// The stretch of the profile (0 from the servo end to the first reversal, 1 to the
    /// second, …) that holds `psi_rad`.
    pub(crate) fn piece_at(&self, psi_rad: f64) -> usize {
        self.reversals.iter().take_while(|&&r| psi_rad >= r).count()
    }

    /// Where stretch `piece` ends (rad), `None` for the last (or a profile without friction).
    pub(crate) fn piece_end(&self, piece: usize) -> Option<f64> {
        if self.mu == 0.0 || self.servo_end_n <= 0.0 {
            return None;
        }
        self.reversals.get(piece).copied()
    }

    /// The tension (N) and dτ/dψ (N/rad) of stretch `piece`'s exponential at `psi_rad`, also
    /// beyond its ends: what an integration step that stays on one stretch evaluates, so that
    /// the step is a smooth function of its start (a step across a reversal is split there).
    pub(crate) fn on_piece(&self, piece: usize, psi_rad: f64) -> (f64, f64) {
        if self.mu == 0.0 || self.servo_end_n <= 0.0 {
            return (self.servo_end_n, 0.0);
        }
        let mut exponent = 0.0;
        let mut from = 0.0;
        let mut slope = self.first_slope();
        for &r in self.reversals.iter().take(piece) {
            exponent += slope * (r - from);
            from = r;
            slope = -slope;
        }
        exponent += slope * (psi_rad - from);
        let tension = self.servo_end_n * libm::exp(exponent);
        (tension, tension * slope)
    }

    /// The tension (N) at wrap angle `psi_rad` (rad) from the servo end.
    pub fn tension_n(&self, psi_rad: f64) -> f64 {
        self.tension_and_rate(psi_rad).0
    }

    /// The largest tension (N) anywhere from the servo end to wrap angle `wrap_rad` (where the
    /// tendon is tied): at the servo, at a reversal or at the tie, the profile being
    /// exponential between. Let out, a tendon carries more inside than its servo holds.
    pub fn largest_n(&self, wrap_rad: f64) -> f64 {
        self.reversals
            .iter()
            .filter(|&&r| r < wrap_rad)
            .map(|&r| self.tension_n(r))
            .chain([self.servo_end_n, self.tension_n(wrap_rad.max(0.0))])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The tension at the servo end (N).
    pub fn servo_end_n(&self) -> f64 {
        self.servo_end_n
    }

    /// The friction coefficient μ.
    pub fn friction_coefficient(&self) -> f64 {
        self.mu
    }

    /// The wrap angles (rad from the servo end, increasing) where the sliding direction
    /// flips: the reversals not yet wiped out.
    pub fn reversals(&self) -> &[f64] {
        &self.reversals
    }

    /// Whether the stretch at the servo end was pulled in (true) or let out (false) last.
    pub fn pulled_last(&self) -> bool {
        self.pulled_first
    }

    /// The tendon's wrap angle where it is tied (rad), in the solve that left this profile.
    pub fn wrap_rad(&self) -> f64 {
        self.wrap_rad
    }

    /// This profile with the wrap angle `wrap_rad` (rad) its solve found at the tie.
    pub(crate) fn with_wrap(mut self, wrap_rad: f64) -> Self {
        self.wrap_rad = wrap_rad;
        self
    }

    /// How far (N) the servo-end tension must move against its last direction before the
    /// whole tendon slides the other way: τ₀·(1 − e^(−2μψ)), ψ the wrap angle at the tie
    /// (exact for a profile of one stretch). Below it a stretch at the far end sticks.
    pub fn stick_band_n(&self) -> f64 {
        self.servo_end_n * -libm::expm1(-2.0 * self.mu * self.wrap_rad)
    }
}

/// What friction leaves on a statics answer ([`StaticsResult::friction`]): each tendon's
/// tension profile (the history the next solve starts from, [`Rod::with_history`]), the
/// tension where it is tied and its wrap angle there.
///
/// [`StaticsResult::friction`]: super::StaticsResult::friction
/// [`Rod::with_history`]: super::Rod::with_history
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionState {
    /// Each tendon's tension profile, robot order.
    pub profiles: heapless::Vec<TensionProfile, MAX_TENDONS>,
    /// The tension (N) of each tendon where it is tied, at its segment's end disk: its servo
    /// tension less what friction took on the way (while pulled), robot order.
    pub distal_tensions_n: crate::TendonValues,
    /// Each tendon's wrap angle (rad): its turning from the servo end to where it is tied.
    pub wrap_angles_rad: crate::TendonValues,
    /// The largest tension (N) anywhere along each tendon: what its rated load is checked
    /// against ([`StaticsResult::over_limit`](super::StaticsResult::over_limit)).
    pub largest_tensions_n: crate::TendonValues,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ln τ along a profile, sampled finely.
    fn ln_tension(p: &TensionProfile, psi: f64) -> f64 {
        libm::log(p.tension_n(psi))
    }

    /// Every profile the rule builds obeys Coulomb's bound |d ln τ/dψ| = μ, is continuous,
    /// and a pull never lowers (a release never raises) the tension anywhere: checked over a
    /// random walk of servo tensions against a brute-force envelope on a grid.
    #[test]
    fn profiles_are_the_envelopes_of_their_history() {
        let mu = 0.3;
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let grid: heapless::Vec<f64, 401> = (0..401).map(|i| i as f64 * 0.01).collect();
        let mut profile = TensionProfile::next(None, 2.0, mu);
        // Once a reversal was dropped for room the brute force remembers more than the profile.
        let mut truncated = false;
        let mut brute: heapless::Vec<f64, 401> =
            grid.iter().map(|&psi| 2.0 * libm::exp(-mu * psi)).collect();
        for _ in 0..200 {
            let tau = 0.5 + 4.0 * next();
            let pulled = tau > profile.servo_end_n();
            let old = profile.clone();
            profile = TensionProfile::next(Some(&profile), tau, mu);
            truncated |= profile.reversals().len() == MAX_REVERSALS;
            for (b, &psi) in brute.iter_mut().zip(&grid) {
                let line = if pulled {
                    tau * libm::exp(-mu * psi)
                } else {
                    tau * libm::exp(mu * psi)
                };
                *b = if pulled { b.max(line) } else { b.min(line) };
                let got = profile.tension_n(psi);
                if !truncated {
                    assert!((got - *b).abs() <= 1e-9 * b.abs(), "{got} vs {b} at {psi}");
                }
                // A step that filled the memory may have dropped the oldest reversal.
                let was = old.tension_n(psi);
                if profile.reversals().len() == MAX_REVERSALS {
                    continue;
                }
                if pulled {
                    assert!(got >= was * (1.0 - 1e-12));
                } else {
                    assert!(got <= was * (1.0 + 1e-12), "{got} > {was} at {psi}");
                }
            }
            for w in grid.windows(2) {
                let rate = (ln_tension(&profile, w[1]) - ln_tension(&profile, w[0])) / 0.01;
                assert!(rate.abs() <= mu + 1e-9, "slope {rate}");
            }
            assert!(profile.reversals().windows(2).all(|w| w[0] < w[1]));
        }
    }

    /// Holding the servo keeps the profile (stick); pulling past every remembered tension
    /// wipes the history out; μ = 0 is a constant tension; slack carries nothing.
    #[test]
    fn stick_wipe_out_and_the_limits() {
        let up = TensionProfile::next(None, 3.0, 0.2);
        let down = TensionProfile::next(Some(&up), 1.0, 0.2);
        assert_eq!(TensionProfile::next(Some(&down), 1.0, 0.2), down);
        assert_eq!(down.reversals().len(), 1);
        let again = TensionProfile::next(Some(&down), 5.0, 0.2);
        assert!(again.reversals().is_empty(), "{again:?}");
        assert!((again.tension_n(2.0) - 5.0 * libm::exp(-0.4)).abs() < 1e-12);
        let frictionless = TensionProfile::next(Some(&down), 2.5, 0.0);
        assert_eq!(frictionless.tension_and_rate(7.0), (2.5, 0.0));
        let slack = TensionProfile::next(Some(&down), 0.0, 0.2);
        assert_eq!(slack.tension_and_rate(1.0), (0.0, 0.0));
    }
}
