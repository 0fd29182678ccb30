//! One-line descriptions of the controller unit's parameters, for the model description: what an
//! importer's user reads beside each `model.*` / `params.*` variable. Written from the control
//! crate's documentation of each field (its full text there).

/// The description of the parameter `name` (`model.*` or `params.*`) of a controller of `kind`
/// (the kind's name, as in `--kind`); `None` for a name without one (a test checks that every
/// kind's every parameter has one).
#[must_use]
pub fn parameter_description(kind: &str, name: &str) -> Option<&'static str> {
    let oracle = kind == "oracle";
    Some(match name {
        // The controller's model of the bench.
        "model.normal_load_n" => "Controller's bench model: vertical load on the wheel Fz",
        "model.rolling_radius_m" => "Controller's bench model: effective rolling radius re",
        "model.wheel_inertia_kg_m2" => "Controller's bench model: wheel + hub + disc inertia Iw",
        "model.brake_gain_nm_per_pa" => {
            "Controller's bench model: brake gain KB (torque per caliper pressure)"
        }
        "model.drum_radius_m" => "Controller's bench model: driver drum radius RT",
        "model.belt_inertia_kg_m2" => "Controller's bench model: belt + drum inertia IB",
        "model.max_pressure_pa" => {
            "Controller's bench model: largest caliper pressure the hydraulics can give"
        }
        // The friction observer (RLS) of the kinds that estimate µ.
        "params.estimator.forgetting" => "Observer: RLS forgetting factor lambda, in (0, 1]",
        "params.estimator.covariance_boost" => "Observer: covariance boost c >= 0 (paper eq. 5)",
        "params.estimator.initial_covariance" => "Observer: initial RLS covariance P(0) > 0",
        "params.estimator.mu_max" => "Observer: the estimated mu is clamped to [0, mu_max]",
        "params.estimator.free_rolling_samples" => {
            "Observer: samples of free rolling (no pressure, no acceleration) before the belt-speed \
             estimate is re-anchored to the wheel"
        }
        "params.estimator.freeze_slip" => {
            "Observer: the RLS holds mu while the slip exceeds this (a nearly locked wheel)"
        }
        "params.estimator.freeze_wheel_speed_mps" => {
            "Observer: the RLS holds mu while the wheel's circumferential speed is below this"
        }
        "params.estimator.pressure_average" => {
            "Observer: use the mean of the two pressures measured at the ends of each interval"
        }
        "params.estimator.pressure_zero_settle_samples" => {
            "Observer: samples of zero command after which the measured pressure is taken as the \
             sensor's offset"
        }
        "params.estimator.skip_stale_readings" => {
            "Observer: skip intervals in which the wheel-speed reading did not change"
        }
        "params.estimator.wheel_notches" => {
            "Observer: notches on the wheel-speed disc (0 = unknown)"
        }
        "params.estimator.wheel_speed_floor" => {
            "Observer: raise the belt-speed estimate to the wheel's circumferential speed when below it"
        }
        // Engagement, cut-out and the slip-rate cap (several kinds).
        "params.cutout_speed_mps" if oracle => {
            "Below this true belt speed the driver's demand passes straight through"
        }
        "params.cutout_speed_mps" => {
            "Below this estimated belt speed the driver's demand passes straight through"
        }
        "params.engage_slip" => "ABS engages when the estimated slip exceeds this",
        "params.engage_decel_mps2" => {
            "ABS also engages when the wheel's circumferential deceleration exceeds this (0 = off)"
        }
        "params.slip_rate_limit_per_s" => {
            "Slip-rate cap: the command never exceeds the pressure the estimated friction balances \
             plus this rate's allowance (0 = off)"
        }
        "params.cap_engage_slip" => "The slip-rate cap acts once the estimated slip exceeded this",
        "params.cap_mu_decay_per_s" => "Decay rate of the slip-rate cap's peak-hold of mu",
        "params.cap_release_slip" => {
            "While the estimated slip exceeds this, the cap's peak-hold of mu is released (1 = never)"
        }
        // The paper's fuzzy controller.
        "params.slip_ref_gain" => "Slip reference = this x road type (paper)",
        "params.slope_min_slip_delta" => {
            "Slope variant: the slope is recomputed only when the slip changed by at least this"
        }
        // Bang-bang and PI.
        "params.slip_ref" => "Fixed slip reference (the target slip)",
        "params.rate_bar_per_s" => "Magnitude of the pressure rate (up or down)",
        "params.kp_bar" if oracle => {
            "Proportional gain at mu* = 1, per unit slip error (scaled by mu*)"
        }
        "params.kp_bar" => "Proportional gain, per unit slip error",
        "params.ki_bar_per_s" if oracle => {
            "Integral gain at mu* = 1, per unit slip error (scaled by mu*)"
        }
        "params.ki_bar_per_s" => "Integral gain, per unit slip error",
        "params.gain_speed_ref_mps" => {
            "Gain scheduling: below this speed the gains scale with the speed (0 = fixed gains)"
        }
        "params.reset_slip" => {
            "Integrator reset: while the estimated slip exceeds this, the integrator is lowered to \
             the pressure the estimated friction balances"
        }
        // The Bosch-style phase controller.
        "params.decel_threshold_mps2" => "Deceleration threshold -a of the wheel",
        "params.accel_threshold_mps2" => "Acceleration threshold +a of the wheel",
        "params.high_accel_threshold_mps2" => "High acceleration threshold +A (>= +a)",
        "params.slip_threshold" => "Slip threshold lambda1 that starts a dump once -a was passed",
        "params.build_rate_bar_per_s" => "Pressure build rate of phase 5 (+A)",
        "params.dump_rate_bar_per_s" => "Smallest pressure dump rate of phases 3 and 8",
        "params.dump_step_fraction" => {
            "A dump pulse lowers the command by this fraction of the lock pressure, in (0, 1]"
        }
        "params.dump_interval_samples" => "Samples from one dump pulse to the next",
        "params.runaway_slip" => {
            "Above this estimated slip the wheel runs away: a dump pulse every sample"
        }
        "params.step_bar" => "Phase 7: largest re-application step",
        "params.step_interval_samples" => "Phase 7: samples between re-application steps",
        "params.step_lock_fraction" => {
            "A re-application step is at most this fraction of the learned lock pressure"
        }
        "params.reapply_fraction" => {
            "Phase 7's first pulse raises the command to at least this fraction of the lock \
             pressure (0 = off)"
        }
        "params.above_lock_slowdown" => {
            "Above the learned lock pressure, re-application slows down by this factor"
        }
        "params.lock_memory_s" => {
            "The learned lock pressure is forgotten after this long without a dump"
        }
        "params.hold_timeout_s" => {
            "Phase 4: the stepped rise begins if +a is not reached within this time"
        }
        "params.accel_filter_samples" => {
            "Wheel acceleration: mean of this many raw differences (plus one per accel_filter_speed_mps)"
        }
        "params.accel_filter_speed_mps" => {
            "Wheel acceleration: one more averaged sample per this much estimated speed (0 = fixed)"
        }
        // The oracle.
        "params.feedforward" => {
            "Add the feedforward pressure that balances the peak friction torque"
        }
        "params.peak_slip_fraction" => "Slip target = this x the true peak slip s*, clamped",
        "params.min_slip_ref" => "Lower clamp of the slip target",
        "params.max_slip_ref" => "Upper clamp of the slip target",
        "params.monotone_slip_ref" => {
            "Slip target on a monotone curve (a peak slip >= 0.95, such as ice)"
        }
        _ => return None,
    })
}
