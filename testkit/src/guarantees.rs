//! The guarantees the controller makes on every tick, whatever it is fed: the one
//! definition used by the property tests (`tests/tests/prop_controller.rs`) and the fuzz
//! target (`fuzz/`). A broken guarantee is described in words, for the failing test's
//! message.

use tst_controller::{Config, Outputs, Telemetry};

/// [-] relative slack on the per-tick limits (one `f32` rounding of `prev + step`)
pub const REL: f32 = 1.0e-5;
/// absolute slack on the per-tick limits, in the limit's unit
pub const ABS: f32 = 1.0e-7;

/// `Err` with a description when `out` (after `prev`) breaks a guarantee of the controller:
///
/// - reel rate finite, `|ṙ| ≤ winch_max_rate_m_s`;
/// - reel-rate change per tick `≤ winch_max_accel_m_s2 · tick_s`, except a jump to exactly
///   zero (by design, `ReelLaw::limit`: inside the hard-stop margin, or with a stop flag
///   set, the command never points toward the stop, and that rule outranks the
///   acceleration limit);
/// - each offset axis finite, `|δ| ≤ offset_travel_m`, change per tick
///   `≤ offset_max_rate_m_s · tick_s`;
/// - every telemetry number finite ([`telemetry_finite`]).
pub fn check_tick(c: &Config, prev: &Outputs, out: &Outputs) -> Result<(), String> {
    let r = out.reel_rate_cmd_m_s;
    if !r.is_finite() || r.abs() > c.winch_max_rate_m_s {
        return Err(format!("reel rate {r} outside ±{}", c.winch_max_rate_m_s));
    }
    let dr = (r - prev.reel_rate_cmd_m_s).abs();
    let dr_max = c.winch_max_accel_m_s2 * c.tick_s;
    if dr > dr_max * (1.0 + REL) + ABS && r != 0.0 {
        return Err(format!(
            "reel rate {} -> {r}: change {dr} > {dr_max}",
            prev.reel_rate_cmd_m_s
        ));
    }
    let step_max = c.offset_max_rate_m_s * c.tick_s;
    for (axis, x, p) in [
        ("u", out.offset_cmd_u_m, prev.offset_cmd_u_m),
        ("v", out.offset_cmd_v_m, prev.offset_cmd_v_m),
    ] {
        if !x.is_finite() || x.abs() > c.offset_travel_m {
            return Err(format!("offset {axis} {x} outside ±{}", c.offset_travel_m));
        }
        if (x - p).abs() > step_max * (1.0 + REL) + ABS {
            return Err(format!(
                "offset {axis} {p} -> {x}: step {} > {step_max}",
                (x - p).abs()
            ));
        }
    }
    telemetry_finite(&out.telemetry)
}

/// Every floating-point number of the telemetry record, by name (a test below keeps the
/// list complete against the record's `Serialize` output).
pub fn telemetry_numbers(t: &Telemetry) -> [(&'static str, &[f32]); 45] {
    use core::slice::from_ref as one;
    let p = &t.precheck;
    [
        ("t_s", one(&t.t_s)),
        ("mode_time_s", one(&t.mode_time_s)),
        ("q_nb2_est", &t.q_nb2_est),
        ("omega_b2_est_rad_s", &t.omega_b2_est_rad_s),
        ("omega_rel_b2_est_rad_s", &t.omega_rel_b2_est_rad_s),
        ("omega_perp_est_rad_s", one(&t.omega_perp_est_rad_s)),
        ("omega_par_est_rad_s", one(&t.omega_par_est_rad_s)),
        ("e_b2_est", &t.e_b2_est),
        ("anchor_angle_est_rad", one(&t.anchor_angle_est_rad)),
        ("tension_filtered_n", one(&t.tension_filtered_n)),
        ("tension_ref_n", one(&t.tension_ref_n)),
        ("tension_modulation_n", one(&t.tension_modulation_n)),
        ("torque_des_b2_n_m", &t.torque_des_b2_n_m),
        ("torque_offset_b2_n_m", &t.torque_offset_b2_n_m),
        ("attitude_sigma_rad", one(&t.attitude_sigma_rad)),
        ("rate_sigma_rad_s", one(&t.rate_sigma_rad_s)),
        ("inertia_est_kg_m2", &t.inertia_est_kg_m2),
        ("inertia_sigma_kg_m2", &t.inertia_sigma_kg_m2),
        ("pose_age_s", one(&t.pose_age_s)),
        (
            "winch_tracking_residual_m_s",
            one(&t.winch_tracking_residual_m_s),
        ),
        (
            "offset_tracking_residual_m",
            one(&t.offset_tracking_residual_m),
        ),
        ("precheck.alpha_max_rad_s2", &p.alpha_max_rad_s2),
        (
            "precheck.alpha_max_working_limit_rad_s2",
            &p.alpha_max_working_limit_rad_s2,
        ),
        ("precheck.time_to_stabilize_s", one(&p.time_to_stabilize_s)),
        (
            "precheck.residual_axial_spin_rad_s",
            one(&p.residual_axial_spin_rad_s),
        ),
        ("precheck.tension_used_n", one(&p.tension_used_n)),
        ("precheck.omega_perp_rad_s", one(&p.omega_perp_rad_s)),
        ("precheck.anchor_angle_rad", one(&p.anchor_angle_rad)),
        ("precheck.energy_j", one(&p.energy_j)),
        ("precheck.capture_energy_j", one(&p.capture_energy_j)),
        ("precheck.damping_torque_n_m", one(&p.damping_torque_n_m)),
        (
            "precheck.spin_down_torque_n_m",
            one(&p.spin_down_torque_n_m),
        ),
        ("precheck.spin_down_s", one(&p.spin_down_s)),
        ("precheck.swing_efficiency", one(&p.swing_efficiency)),
        ("precheck.slack_per_turn_s", one(&p.slack_per_turn_s)),
        ("precheck.tracking_error_m", one(&p.tracking_error_m)),
        ("precheck.stretch_margin_m", one(&p.stretch_margin_m)),
        ("precheck.reel_tracking", one(&p.reel_tracking)),
        ("precheck.saturated_s", one(&p.saturated_s)),
        ("precheck.anchor_speed_m_s", one(&p.anchor_speed_m_s)),
        ("precheck.approach_m_s", one(&p.approach_m_s)),
        (
            "precheck.tension_correction_m_s",
            one(&p.tension_correction_m_s),
        ),
        ("precheck.limit_value_si", one(&p.limit_value_si)),
        ("precheck.limit_bound_si", one(&p.limit_bound_si)),
        (
            "command.budget_s",
            match &t.command {
                Some(tst_controller::CommandAck {
                    command: tst_controller::Telecommand::SetPrecheckBudget { budget_s },
                    ..
                }) => one(budget_s),
                _ => &[],
            },
        ),
    ]
}

/// `Err` naming the first non-finite number of the telemetry record.
pub fn telemetry_finite(t: &Telemetry) -> Result<(), String> {
    for (name, values) in telemetry_numbers(t) {
        if let Some(x) = values.iter().find(|x| !x.is_finite()) {
            return Err(format!("telemetry {name} = {x}"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `f32` leaf of the record's serialised form, counted.
    fn float_leaves(v: &serde_json::Value) -> usize {
        match v {
            serde_json::Value::Number(n) if n.is_f64() => 1,
            serde_json::Value::Array(a) => a.iter().map(float_leaves).sum(),
            serde_json::Value::Object(o) => o.values().map(float_leaves).sum(),
            _ => 0,
        }
    }

    #[test]
    fn the_number_list_covers_every_float_of_the_telemetry_record() {
        // with no telecommand, and with the one that carries a number
        let with_budget = Telemetry {
            command: Some(tst_controller::CommandAck {
                command: tst_controller::Telecommand::SetPrecheckBudget { budget_s: 5.0 },
                refused: None,
            }),
            ..Telemetry::default()
        };
        for t in [Telemetry::default(), with_budget] {
            let listed: usize = telemetry_numbers(&t).iter().map(|(_, v)| v.len()).sum();
            let serialised = serde_json::to_value(t).map(|v| float_leaves(&v));
            assert_eq!(Ok(listed), serialised.map_err(|e| e.to_string()));
        }
    }

    #[test]
    fn a_non_finite_number_anywhere_is_named() {
        let mut t = Telemetry::default();
        assert_eq!(telemetry_finite(&t), Ok(()));
        t.precheck.saturated_s = f32::NAN;
        let e = telemetry_finite(&t).err().unwrap_or_default();
        assert!(e.contains("precheck.saturated_s"), "{e}");
        let mut t = Telemetry::default();
        t.e_b2_est[2] = f32::NEG_INFINITY;
        let e = telemetry_finite(&t).err().unwrap_or_default();
        assert!(e.contains("e_b2_est"), "{e}");
    }
}
