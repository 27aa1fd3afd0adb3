//! Validation of a deserialised scenario file, field by field, with the workspace's one
//! set of checks (`tst_hal::field`, the same rules the drivers and the flight
//! configuration use). The first offending field is reported with its full dotted path
//! and the value it had.

use std::fmt::Display;

use tst_hal::field::{self, FieldError};

use super::error::ScenarioError;
use super::schema::{
    CommandKind, CommandSpec, ControllerSection, Dispersions, FaultKind, FaultSpec, IntegratorKind,
    ModelKind, Sampling, ScenarioFile, WinchSection,
};

type R<T> = Result<T, ScenarioError>;

/// The outcome of one `tst_hal::field` check, the error placed at `path` with `detail`.
fn at<T>(path: &str, r: Result<T, FieldError>, detail: impl Display) -> R<T> {
    r.map_err(|e| ScenarioError::of(path, e, detail))
}

fn finite(path: &str, v: f64) -> R<f64> {
    at(path, field::finite("", v), format_args!(", got {v}"))
}

fn positive(path: &str, v: f64) -> R<f64> {
    at(path, field::positive("", v), format_args!(", got {v}"))
}

fn non_negative(path: &str, v: f64) -> R<f64> {
    at(path, field::non_negative("", v), format_args!(", got {v}"))
}

fn in_range(path: &str, v: f64, lo: f64, hi: f64) -> R<f64> {
    at(
        path,
        field::in_range("", v, lo, hi),
        format_args!(" [{lo}, {hi}], got {v}"),
    )
}

/// Every component finite, each named by its index (`debris.anchor_b2_m[1]`).
fn finite3(path: &str, v: &[f64; 3]) -> R<()> {
    for (i, c) in v.iter().enumerate() {
        finite(&format!("{path}[{i}]"), *c)?;
    }
    Ok(())
}

/// `Ok` when `ok`, else a refusal of `path` for `reason`.
fn require(path: &str, ok: bool, reason: &'static str) -> R<()> {
    field::require("", ok, reason).map_err(|e| ScenarioError::new(path, e.reason))
}

/// A physically possible inertia (`tst_hal::field::inertia`); a refusal gives the
/// principal moments.
fn inertia(path: &str, j: &[[f64; 3]; 3]) -> R<()> {
    for (i, row) in j.iter().enumerate() {
        finite3(&format!("{path}[{i}]"), row)?;
    }
    at(
        path,
        field::inertia("", *j),
        format_args!(", principal moments {:.6?}", field::principal_moments(j)),
    )?;
    Ok(())
}

/// Two orthonormal axes; the second is named when only the orthogonality fails.
fn orthonormal_pair(path: &str, a: &[[f64; 3]; 2]) -> R<()> {
    let (u, v) = (format!("{path}[0]"), format!("{path}[1]"));
    finite3(&u, &a[0])?;
    finite3(&v, &a[1])?;
    field::orthonormal_pair("0", a[0], "1", a[1]).map_err(|e| {
        let which = if e.field == "0" { &u } else { &v };
        ScenarioError::new(which, e.reason)
    })
}

fn sampling(path: &str, s: &Sampling, tick_s: f64) -> R<()> {
    let rate_path = format!("{path}.rate_hz");
    let rate = positive(&rate_path, s.rate_hz)?;
    at(
        &rate_path,
        field::require(
            "",
            rate * tick_s <= 1.0 + 1e-9,
            "must not exceed the control rate",
        ),
        format_args!(" {} Hz, got {rate}", 1.0 / tick_s),
    )?;
    non_negative(&format!("{path}.latency_s"), s.latency_s)?;
    in_range(
        &format!("{path}.dropout_probability"),
        s.dropout_probability,
        0.0,
        1.0,
    )?;
    Ok(())
}

/// Check every field of `f`; the first refusal, by its dotted path.
pub fn validate(f: &ScenarioFile) -> R<()> {
    require(
        "name",
        !(f.name.trim().is_empty() || f.name.contains(['/', '\\'])),
        "must be a non-empty name without path separators",
    )?;
    positive("duration_s", f.duration_s)?;

    let i = &f.integrator;
    let tick = positive("integrator.tick_s", i.tick_s)?;
    require(
        "duration_s",
        f.duration_s >= tick,
        "must be at least one control tick",
    )?;
    require("integrator.substeps", i.substeps >= 1, "must be ≥ 1")?;
    positive("integrator.rtol", i.rtol)?;
    positive("integrator.atol", i.atol)?;

    let o = &f.orbit;
    non_negative("orbit.mu_m3_s2", o.mu_m3_s2)?;
    if o.mu_m3_s2 > 0.0 {
        positive("orbit.altitude_km", o.altitude_km)?;
    } else {
        finite("orbit.altitude_km", o.altitude_km)?;
    }
    in_range("orbit.inclination_deg", o.inclination_deg, 0.0, 180.0)?;
    finite("orbit.raan_deg", o.raan_deg)?;
    finite("orbit.arg_latitude_deg", o.arg_latitude_deg)?;

    let t = &f.tug;
    positive("tug.mass_kg", t.mass_kg)?;
    inertia("tug.inertia_kg_m2", &t.inertia_kg_m2)?;
    finite3("tug.anchor_b1_m", &t.anchor_b1_m)?;
    finite3("tug.initial_tilt_deg", &t.initial_tilt_deg)?;
    finite3("tug.initial_rate_deg_s", &t.initial_rate_deg_s)?;
    non_negative("tug.thrust.thrust_n", t.thrust.thrust_n)?;
    finite3("tug.thrust.axis_b1", &t.thrust.axis_b1)?;
    let [x, y, z] = t.thrust.axis_b1;
    require(
        "tug.thrust.axis_b1",
        (x * x + y * y + z * z).sqrt() >= 1e-9,
        "must be a non-zero direction",
    )?;
    let mut prev_end = f64::NEG_INFINITY;
    for (k, s) in t.thrust.schedule.iter().enumerate() {
        let p = format!("tug.thrust.schedule[{k}]");
        non_negative(&format!("{p}.start_s"), s.start_s)?;
        finite(&format!("{p}.end_s"), s.end_s)?;
        non_negative(&format!("{p}.thrust_n"), s.thrust_n)?;
        if let Some(end) = s.end_thrust_n {
            non_negative(&format!("{p}.end_thrust_n"), end)?;
        }
        require(
            &format!("{p}.end_s"),
            s.end_s > s.start_s,
            "must be after start_s",
        )?;
        require(
            &format!("{p}.start_s"),
            s.start_s >= prev_end,
            "segments must be in time order and not overlap",
        )?;
        prev_end = s.end_s;
    }
    non_negative("tug.adcs.kp_n_m", t.adcs.kp_n_m)?;
    non_negative("tug.adcs.kd_n_m_s", t.adcs.kd_n_m_s)?;
    positive("tug.adcs.max_torque_n_m", t.adcs.max_torque_n_m)?;
    if let Some(to) = &t.offset {
        orthonormal_pair("tug.offset.axes_b1", &to.axes_b1)?;
        let travel = positive("tug.offset.travel_m", to.travel_m)?;
        positive("tug.offset.max_rate_m_s", to.max_rate_m_s)?;
        positive("tug.offset.tau_s", to.tau_s)?;
        for (name, v) in [("initial_m", &to.initial_m), ("command_m", &to.command_m)] {
            for (k, c) in v.iter().enumerate() {
                in_range(&format!("tug.offset.{name}[{k}]"), *c, -travel, travel)?;
            }
        }
    }

    let d = &f.debris;
    positive("debris.mass_kg", d.mass_kg)?;
    inertia("debris.inertia_kg_m2", &d.inertia_kg_m2)?;
    finite3("debris.anchor_b2_m", &d.anchor_b2_m)?;
    finite3("debris.initial_tilt_deg", &d.initial_tilt_deg)?;
    finite3("debris.initial_rate_deg_s", &d.initial_rate_deg_s)?;

    let off = &f.offset;
    orthonormal_pair("offset.axes_b2", &off.axes_b2)?;
    non_negative("offset.travel_m", off.travel_m)?;
    positive("offset.max_rate_m_s", off.max_rate_m_s)?;
    positive("offset.tau_s", off.tau_s)?;

    let w = &f.winch;
    positive("winch.max_rate_m_s", w.max_rate_m_s)?;
    positive("winch.max_accel_m_s2", w.max_accel_m_s2)?;
    positive("winch.min_length_m", w.min_length_m)?;
    positive("winch.max_length_m", w.max_length_m)?;
    positive("winch.tau_s", w.tau_s)?;
    require(
        "winch.max_length_m",
        w.max_length_m > w.min_length_m,
        "must exceed winch.min_length_m",
    )?;

    let te = &f.tether;
    let l = positive("tether.length_m", te.length_m)?;
    at(
        "tether.length_m",
        field::require("", l >= w.min_length_m, "shorter than the winch minimum"),
        format_args!(", {l} m < winch.min_length_m = {} m", w.min_length_m),
    )?;
    at(
        "tether.length_m",
        field::require("", l <= w.max_length_m, "longer than the winch maximum"),
        format_args!(", {l} m > winch.max_length_m = {} m", w.max_length_m),
    )?;
    positive("tether.ea_n", te.ea_n)?;
    non_negative("tether.damping_n_s", te.damping_n_s)?;
    let wl = positive("tether.working_limit_n", te.working_limit_n)?;
    let brk = positive("tether.break_n", te.break_n)?;
    require(
        "tether.working_limit_n",
        wl < brk,
        "must be below tether.break_n",
    )?;
    let slack = non_negative("tether.initial_slack_m", te.initial_slack_m)?;
    require(
        "tether.initial_slack_m",
        slack < l,
        "must be shorter than the tether",
    )?;
    lumped_tether(f)?;
    let norm = |a: &[f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let reach = norm(&t.anchor_b1_m) + norm(&d.anchor_b2_m) + off.travel_m * 2.0;
    require(
        "tether.length_m",
        l > reach,
        "must exceed the anchor lever arms (bodies would overlap)",
    )?;

    let s = &f.sensors;
    sampling("sensors.pose", &s.pose.sampling, tick)?;
    non_negative("sensors.pose.attitude_noise_deg", s.pose.attitude_noise_deg)?;
    finite3("sensors.pose.attitude_bias_deg", &s.pose.attitude_bias_deg)?;
    non_negative("sensors.pose.position_noise_m", s.pose.position_noise_m)?;
    sampling("sensors.tension", &s.tension.sampling, tick)?;
    non_negative("sensors.tension.noise_n", s.tension.noise_n)?;
    finite("sensors.tension.bias_n", s.tension.bias_n)?;
    non_negative("sensors.tension.quantum_n", s.tension.quantum_n)?;
    sampling("sensors.direction", &s.direction.sampling, tick)?;
    non_negative("sensors.direction.noise_deg", s.direction.noise_deg)?;
    non_negative("sensors.direction.min_tension_n", s.direction.min_tension_n)?;
    sampling("sensors.tug_attitude", &s.tug_attitude.sampling, tick)?;
    non_negative(
        "sensors.tug_attitude.attitude_noise_deg",
        s.tug_attitude.attitude_noise_deg,
    )?;
    non_negative(
        "sensors.tug_attitude.rate_noise_deg_s",
        s.tug_attitude.rate_noise_deg_s,
    )?;
    non_negative("sensors.winch.length_quantum_m", s.winch.length_quantum_m)?;
    non_negative("sensors.winch.rate_noise_m_s", s.winch.rate_noise_m_s)?;
    non_negative("sensors.offset.quantum_m", s.offset.quantum_m)?;

    if let Some(c) = &f.controller {
        controller(c, w)?;
    }
    faults(&f.faults, f.duration_s)?;
    commands(&f.commands, f.duration_s)?;
    if let Some(d) = &f.dispersions {
        dispersions(d)?;
    }
    finite3("initial.system_rate_deg_s", &f.initial.system_rate_deg_s)?;
    Ok(())
}

/// The `[controller]` beliefs: each as its truth counterpart is checked
/// (`controller.debris_mass_kg`).
fn controller(c: &ControllerSection, w: &WinchSection) -> R<()> {
    let p = |name: &str| format!("controller.{name}");
    if let Some(j) = &c.nominal_debris_inertia_kg_m2 {
        inertia(&p("nominal_debris_inertia_kg_m2"), j)?;
    }
    for (name, v) in [
        ("debris_mass_kg", c.debris_mass_kg),
        ("tug_mass_kg", c.tug_mass_kg),
        ("tether_ea_n", c.tether_ea_n),
    ] {
        if let Some(v) = v {
            positive(&p(name), v)?;
        }
    }
    for (name, v) in [
        ("thrust_n", c.thrust_n),
        ("offset_travel_m", c.offset_travel_m),
        ("pose_attitude_noise_deg", c.pose_attitude_noise_deg),
        ("pose_position_noise_m", c.pose_position_noise_m),
        ("tension_noise_n", c.tension_noise_n),
        ("direction_noise_deg", c.direction_noise_deg),
        ("tug_attitude_noise_deg", c.tug_attitude_noise_deg),
    ] {
        if let Some(v) = v {
            non_negative(&p(name), v)?;
        }
    }
    if let Some(a) = &c.debris_anchor_b2_m {
        finite3(&p("debris_anchor_b2_m"), a)?;
    }
    if let Some(l) = c.tether_length_m {
        let path = p("tether_length_m");
        let l = positive(&path, l)?;
        at(
            &path,
            field::require("", l >= w.min_length_m, "shorter than the winch minimum"),
            format_args!(", {l} m < winch.min_length_m = {} m", w.min_length_m),
        )?;
        at(
            &path,
            field::require("", l <= w.max_length_m, "longer than the winch maximum"),
            format_args!(", {l} m > winch.max_length_m = {} m", w.max_length_m),
        )?;
    }
    Ok(())
}

/// The `[[commands]]` entries (`commands[0].t_s`).
fn commands(commands: &[CommandSpec], duration_s: f64) -> R<()> {
    for (k, c) in commands.iter().enumerate() {
        let path = |name: &str| format!("commands[{k}].{name}");
        at(
            &path("t_s"),
            field::in_range("", c.t_s, 0.0, duration_s),
            format_args!(" [0, duration_s], got {}", c.t_s),
        )?;
        let wants_budget = c.kind == CommandKind::SetPrecheckBudget;
        match c.budget_s {
            // the controller checks the range (and refuses, reported): a scenario may send
            // a budget it refuses, never a non-finite one
            Some(b) if wants_budget => {
                finite(&path("budget_s"), b)?;
            }
            None if wants_budget => require(
                &path("budget_s"),
                false,
                "required for kind set-precheck-budget",
            )?,
            Some(_) => require(
                &path("budget_s"),
                false,
                "only for kind set-precheck-budget",
            )?,
            None => {}
        }
    }
    Ok(())
}

/// The `[[faults]]` entries (`faults[2].start_s`).
fn faults(faults: &[FaultSpec], duration_s: f64) -> R<()> {
    for (k, f) in faults.iter().enumerate() {
        let path = |name: &str| format!("faults[{k}].{name}");
        at(
            &path("start_s"),
            field::in_range("", f.start_s, 0.0, duration_s),
            format_args!(" [0, duration_s], got {}", f.start_s),
        )?;
        if let Some(d) = f.duration_s {
            positive(&path("duration_s"), d)?;
        }
        let need = |name: &str, present: bool| {
            at(
                &path(name),
                field::require("", present, "required"),
                format_args!(" for kind {:?}", f.kind),
            )
        };
        // a key the kind does not use is a mistake (and, unchecked, a NaN there survived
        // validation and broke the TOML round trip: found by the scenario_loader fuzz
        // target, 2026-12-18)
        let uses = |key: &str| -> bool {
            match key {
                "fraction" => f.kind == FaultKind::PoseOutliers,
                "factor" => matches!(f.kind, FaultKind::TensionBias | FaultKind::ThrustScale),
                "rate_m_s" => f.kind == FaultKind::WinchRunaway,
                "axis" => f.kind == FaultKind::OffsetAxisDead,
                "sensor" | "value" => f.kind == FaultKind::NonFinite,
                "jump_s" => f.kind == FaultKind::ClockJump,
                "latency_s" => f.kind == FaultKind::PoseLag,
                "device" => f.kind == FaultKind::WriteError,
                _ => true,
            }
        };
        let present = [
            ("fraction", f.fraction.is_some()),
            ("factor", f.factor.is_some()),
            ("rate_m_s", f.rate_m_s.is_some()),
            ("axis", f.axis.is_some()),
            ("sensor", f.sensor.is_some()),
            ("value", f.value.is_some()),
            ("jump_s", f.jump_s.is_some()),
            ("latency_s", f.latency_s.is_some()),
            ("device", f.device.is_some()),
        ];
        for (key, is_set) in present {
            at(
                &path(key),
                field::require("", !is_set || uses(key), "not used"),
                format_args!(" by kind {:?}", f.kind),
            )?;
        }
        match f.kind {
            FaultKind::PoseOutliers => {
                need("fraction", f.fraction.is_some())?;
                in_range(&path("fraction"), f.fraction.unwrap_or(0.0), 0.0, 1.0)?;
            }
            FaultKind::NonFinite => {
                need("sensor", f.sensor.is_some())?;
                need("value", f.value.is_some())?;
            }
            FaultKind::TensionBias | FaultKind::ThrustScale => {
                need("factor", f.factor.is_some())?;
                non_negative(&path("factor"), f.factor.unwrap_or(0.0))?;
            }
            FaultKind::WinchRunaway => {
                need("rate_m_s", f.rate_m_s.is_some())?;
                finite(&path("rate_m_s"), f.rate_m_s.unwrap_or(0.0))?;
            }
            FaultKind::OffsetAxisDead => {
                need("axis", f.axis.is_some())?;
                require(
                    &path("axis"),
                    f.axis.unwrap_or(0) <= 1,
                    "must be 0 (u) or 1 (v)",
                )?;
            }
            FaultKind::ClockJump => {
                need("jump_s", f.jump_s.is_some())?;
                finite(&path("jump_s"), f.jump_s.unwrap_or(0.0))?;
            }
            FaultKind::ClockFreeze | FaultKind::WinchIgnoresCommands => {
                need("duration_s", f.duration_s.is_some())?;
            }
            FaultKind::PoseLag => {
                need("latency_s", f.latency_s.is_some())?;
                non_negative(&path("latency_s"), f.latency_s.unwrap_or(0.0))?;
            }
            FaultKind::WriteError => {
                need("duration_s", f.duration_s.is_some())?;
                need("device", f.device.is_some())?;
            }
            FaultKind::TetherBreak => require(
                &path("duration_s"),
                f.duration_s.is_none(),
                "a tether break is permanent",
            )?,
            _ => {}
        }
    }
    Ok(())
}

/// The `[dispersions]` section (`dispersions.inertia_fraction`).
fn dispersions(d: &Dispersions) -> R<()> {
    let fractions = [
        ("inertia_fraction", d.inertia_fraction),
        ("rate_magnitude_fraction", d.rate_magnitude_fraction),
        ("sensor_noise_fraction", d.sensor_noise_fraction),
        ("thrust_fraction", d.thrust_fraction),
        ("offset_travel_fraction", d.offset_travel_fraction),
        ("tether_stiffness_fraction", d.tether_stiffness_fraction),
    ];
    for (name, v) in fractions {
        let r = field::in_range("", v, 0.0, 1.0)
            .and_then(|v| field::require("", v < 1.0, "out of range"));
        at(
            &format!("dispersions.{name}"),
            r,
            format_args!(" [0, 1), got {v}"),
        )?;
    }
    non_negative(
        "dispersions.products_of_inertia_kg_m2",
        d.products_of_inertia_kg_m2,
    )?;
    in_range(
        "dispersions.rate_direction_deg",
        d.rate_direction_deg,
        0.0,
        180.0,
    )?;
    Ok(())
}

/// `[tether] model = "lumped"`: its node count and density, and the full model under it.
fn lumped_tether(f: &ScenarioFile) -> R<()> {
    let te = &f.tether;
    if te.model.is_massless() {
        require(
            "tether.nodes",
            te.nodes.is_none(),
            "only with tether.model = \"lumped\"",
        )?;
        return require(
            "tether.linear_density_kg_m",
            te.linear_density_kg_m.is_none(),
            "only with tether.model = \"lumped\"",
        );
    }
    require(
        "tether.model",
        f.model == ModelKind::Full,
        "\"lumped\" needs model = \"full\" (the simplified models have a massless tether)",
    )?;
    let Some(nodes) = te.nodes else {
        return require(
            "tether.nodes",
            false,
            "required with tether.model = \"lumped\"",
        );
    };
    require(
        "tether.nodes",
        LUMPED_NODES.contains(&nodes),
        "must be one of 1 to 12, 16, 20 or 24",
    )?;
    let Some(rho) = te.linear_density_kg_m else {
        return require(
            "tether.linear_density_kg_m",
            false,
            "required with tether.model = \"lumped\"",
        );
    };
    positive("tether.linear_density_kg_m", rho)?;
    if f.integrator.kind == IntegratorKind::Rk4 {
        let h_s = f.integrator.tick_s / f64::from(f.integrator.substeps);
        let lambda = lumped_fastest_rate_1_s(te.ea_n, te.damping_n_s, rho, te.length_m, nodes);
        let needed = (f.integrator.tick_s * lambda / RK4_STABLE_H_LAMBDA).ceil();
        at(
            "integrator.substeps",
            field::require(
                "",
                h_s * lambda <= RK4_STABLE_H_LAMBDA,
                "RK4 step too long for the lumped tether (unstable)",
            ),
            format_args!(
                ": step {h_s:.3e} s, the chain's fastest rate {lambda:.3e} 1/s needs at least {needed} substeps"
            ),
        )?;
    }
    Ok(())
}

/// [-] the largest `h·|λ|` the RK4 steps of a lumped tether may take: inside RK4's
/// stability region on both axes (2.78 real, 2.83 imaginary), with a margin.
pub const RK4_STABLE_H_LAMBDA: f64 = 2.5;

/// [1/s] the fastest rate of a lumped tether of `nodes` beads (axial stiffness `ea_n`,
/// strain-rate damping `c_n_s`, density `rho_kg_m`, length `l_m`): beads of mass
/// `m = ρ l/(N + 1)` between segments of stiffness `k = EA/l_s` and damping `c = C/l_s`,
/// the bodies far heavier (fixed ends), have the modes `m λ² + c μ λ + k μ = 0` with the
/// chain's eigenvalues `μ_j = 4 sin²(jπ/(2(N + 1)))`; `|λ|` is largest at `μ_N`:
/// `(cμ + √(c²μ² − 4mkμ))/(2m)` when overdamped, `√(kμ/m)` otherwise.
pub fn lumped_fastest_rate_1_s(ea_n: f64, c_n_s: f64, rho_kg_m: f64, l_m: f64, nodes: u32) -> f64 {
    let n = f64::from(nodes) + 1.0;
    let l_s = l_m / n;
    let m = rho_kg_m * l_m / n;
    let (k, c) = (ea_n / l_s, c_n_s / l_s);
    let mu = 4.0
        * (f64::from(nodes) * std::f64::consts::PI / (2.0 * n))
            .sin()
            .powi(2);
    let disc = c * c * mu * mu - 4.0 * m * k * mu;
    if disc > 0.0 {
        (c * mu + disc.sqrt()) / (2.0 * m)
    } else {
        (k * mu / m).sqrt()
    }
}

/// [-] the bead counts a lumped tether may have (each is its own compiled state size).
pub const LUMPED_NODES: [u32; 15] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 16, 20, 24];
