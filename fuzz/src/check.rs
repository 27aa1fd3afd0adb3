//! The properties every tick must satisfy (the same as `tests/tests/prop_controller.rs`).

use tst_controller::{Config, Outputs, Telemetry};

/// Relative and absolute slack on the per-tick limits (one f32 rounding of `prev + step`).
const REL: f32 = 1.0e-5;
const ABS: f32 = 1.0e-7;

/// `Err` with a description when `out` (after `prev`) breaks a guarantee of the controller.
///
/// - reel rate finite, `|ṙ| ≤ winch_max_rate_m_s`;
/// - reel-rate change per tick `≤ winch_max_accel_m_s2 · tick_s`, except a jump to exactly
///   zero (the hard-stop rule: inside the stop margin, or with a stop flag set, the command
///   never points toward the stop, and that rule outranks the acceleration limit);
/// - each offset axis finite, `|δ| ≤ offset_travel_m`, change per tick
///   `≤ offset_max_rate_m_s · tick_s`;
/// - every telemetry number finite.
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

/// `Err` naming the first non-finite telemetry number.
pub fn telemetry_finite(t: &Telemetry) -> Result<(), String> {
    let p = &t.precheck;
    let scalars = [
        ("t_s", t.t_s),
        ("mode_time_s", t.mode_time_s),
        ("omega_perp_est_rad_s", t.omega_perp_est_rad_s),
        ("omega_par_est_rad_s", t.omega_par_est_rad_s),
        ("anchor_angle_est_rad", t.anchor_angle_est_rad),
        ("tension_filtered_n", t.tension_filtered_n),
        ("tension_ref_n", t.tension_ref_n),
        ("tension_modulation_n", t.tension_modulation_n),
        ("attitude_sigma_rad", t.attitude_sigma_rad),
        ("rate_sigma_rad_s", t.rate_sigma_rad_s),
        ("pose_age_s", t.pose_age_s),
        ("precheck.time_to_stabilize_s", p.time_to_stabilize_s),
        (
            "precheck.residual_axial_spin_rad_s",
            p.residual_axial_spin_rad_s,
        ),
        ("precheck.tension_used_n", p.tension_used_n),
        ("precheck.omega_perp_rad_s", p.omega_perp_rad_s),
        ("precheck.anchor_angle_rad", p.anchor_angle_rad),
        ("precheck.energy_j", p.energy_j),
        ("precheck.capture_energy_j", p.capture_energy_j),
        ("precheck.damping_torque_n_m", p.damping_torque_n_m),
    ];
    for (name, x) in scalars {
        if !x.is_finite() {
            return Err(format!("telemetry {name} = {x}"));
        }
    }
    let arrays: [(&str, &[f32]); 8] = [
        ("q_nb2_est", &t.q_nb2_est),
        ("omega_b2_est_rad_s", &t.omega_b2_est_rad_s),
        ("omega_rel_b2_est_rad_s", &t.omega_rel_b2_est_rad_s),
        ("e_b2_est", &t.e_b2_est),
        ("torque_des_b2_n_m", &t.torque_des_b2_n_m),
        ("torque_offset_b2_n_m", &t.torque_offset_b2_n_m),
        ("precheck.alpha_max_rad_s2", &p.alpha_max_rad_s2),
        (
            "precheck.alpha_max_working_limit_rad_s2",
            &p.alpha_max_working_limit_rad_s2,
        ),
    ];
    for (name, a) in arrays {
        if let Some(x) = a.iter().find(|x| !x.is_finite()) {
            return Err(format!("telemetry {name} has {x}"));
        }
    }
    Ok(())
}

/// Equality of two outputs, the commands bit for bit (determinism; the telemetry is
/// checked finite separately, so `==` on it is exact).
pub fn same_bits(a: &Outputs, b: &Outputs) -> bool {
    a == b
        && a.reel_rate_cmd_m_s.to_bits() == b.reel_rate_cmd_m_s.to_bits()
        && a.offset_cmd_u_m.to_bits() == b.offset_cmd_u_m.to_bits()
        && a.offset_cmd_v_m.to_bits() == b.offset_cmd_v_m.to_bits()
}
