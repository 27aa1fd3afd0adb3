//! The plant as the controller knows it: the derived quantities several stages share,
//! each computed here and only here from the configuration.
//!
//! - the debris-side anchor geometry ([`Anchor`]: `a2`, `â2`, the stage axes);
//! - the debris's nominal inertia and its inverse ([`DebrisInertia`]);
//! - the towing tension `T_n = F m2 / (m1 + m2)` and the reduced mass
//!   `m* = m1 m2 / (m1 + m2)` ([`Config::nominal_tension_n`], [`Config::reduced_mass_kg`]);
//! - the small-angle pendulum about the towing line: its stiffness `T_n |a2|`, its moment
//!   `J⊥ = (tr J − â2ᵀ J â2) / 2` and its critical damping `2√(T_n |a2| J⊥)` ([`Plant`]).
//!
//! A stage that needs one of these takes it from [`Plant`] when its parameters are parsed
//! ([`Params::new`](crate::Params::new)); no stage reads another stage's parameters for
//! them. Imports only [`config`](crate::config).

use crate::config::Config;
use nalgebra::{Matrix3, Vector3};
use tst_hal::FieldError;

/// [m] The debris-side anchor: `p2 = a2 + u m_u + v m_v` in `B2` (SPEC §3, offset actuator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// [m] anchor at zero offset, from `C2`, in `B2`
    a2_b2_m: Vector3<f32>,
    /// [-] `a2 / |a2|` (the validated lever is not zero)
    a2_hat_b2: Vector3<f32>,
    /// [-] first stage axis `m_u` (unit) in `B2`
    axis_u_b2: Vector3<f32>,
    /// [-] second stage axis `m_v` (unit, ⟂ `m_u`) in `B2`
    axis_v_b2: Vector3<f32>,
}

impl Anchor {
    fn of(config: &Config) -> Anchor {
        let a2 = Vector3::from(config.anchor_a2_b2_m);
        Anchor {
            a2_b2_m: a2,
            a2_hat_b2: a2 / a2.norm(),
            axis_u_b2: Vector3::from(config.offset_axis_u_b2),
            axis_v_b2: Vector3::from(config.offset_axis_v_b2),
        }
    }

    /// [m] anchor at zero offset `a2`, in `B2`.
    pub fn a2_b2_m(&self) -> Vector3<f32> {
        self.a2_b2_m
    }

    /// [-] unit vector along the anchor lever, `a2 / |a2|`, in `B2`.
    pub fn a2_hat_b2(&self) -> Vector3<f32> {
        self.a2_hat_b2
    }

    /// [-] first stage axis `m_u`, in `B2`.
    pub fn axis_u_b2(&self) -> Vector3<f32> {
        self.axis_u_b2
    }

    /// [-] second stage axis `m_v`, in `B2`.
    pub fn axis_v_b2(&self) -> Vector3<f32> {
        self.axis_v_b2
    }

    /// [m] anchor position `p2 = a2 + u m_u + v m_v` in `B2` for the offset `(u, v)` [m].
    #[inline]
    pub fn p2_b2_m(&self, u_m: f32, v_m: f32) -> Vector3<f32> {
        self.a2_b2_m + self.axis_u_b2 * u_m + self.axis_v_b2 * v_m
    }

    /// [m] the offset part `M2 δ = u m_u + v m_v` in `B2`.
    #[inline]
    pub fn offset_b2_m(&self, u_m: f32, v_m: f32) -> Vector3<f32> {
        self.axis_u_b2 * u_m + self.axis_v_b2 * v_m
    }
}

/// [kg·m²] The debris's nominal inertia `J` about `C2` in `B2`, and its inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DebrisInertia {
    /// [kg·m²] `J`
    j_b2: Matrix3<f32>,
    /// [1/(kg·m²)] `J⁻¹`
    j_inv_b2: Matrix3<f32>,
    /// [1/(kg·m²)²] `J⁻¹ J⁻ᵀ` (the estimator's rate process noise per unit torque variance)
    j_inv_j_inv_t_b2: Matrix3<f32>,
}

impl DebrisInertia {
    fn of(config: &Config) -> Result<DebrisInertia, FieldError> {
        let [[a, b, c], [d, e, f], [g, h, i]] = config.debris_inertia_b2_kg_m2;
        // row-major, as the configuration writes it
        let j = Matrix3::new(a, b, c, d, e, f, g, h, i);
        // Validated positive definite; only an f32 underflow of the determinant is left.
        let j_inv = j.try_inverse().ok_or(FieldError::new(
            "debris_inertia_b2_kg_m2",
            "must be invertible in single precision",
        ))?;
        Ok(DebrisInertia {
            j_b2: j,
            j_inv_b2: j_inv,
            j_inv_j_inv_t_b2: j_inv * j_inv.transpose(),
        })
    }

    /// [kg·m²] `J` in `B2`.
    pub fn j_b2(&self) -> &Matrix3<f32> {
        &self.j_b2
    }

    /// [1/(kg·m²)] `J⁻¹` in `B2`.
    pub fn j_inv_b2(&self) -> &Matrix3<f32> {
        &self.j_inv_b2
    }

    /// [1/(kg·m²)²] `J⁻¹ J⁻ᵀ` in `B2`.
    pub fn j_inv_j_inv_t_b2(&self) -> &Matrix3<f32> {
        &self.j_inv_j_inv_t_b2
    }

    /// [kg·m²] mean moment about the axes perpendicular to the unit vector `axis`:
    /// `(tr J − âᵀ J â) / 2`, the moment of the pendulum swing about the towing line.
    pub fn perpendicular_moment_kg_m2(&self, axis: &Vector3<f32>) -> f32 {
        0.5 * (self.j_b2.trace() - axis.dot(&(self.j_b2 * axis)))
    }
}

impl Config {
    /// [N] steady towing tension `T_n = F m2 / (m1 + m2)`.
    pub fn nominal_tension_n(&self) -> f32 {
        let m = self.tug_mass_kg + self.debris_mass_kg;
        if m > 0.0 {
            self.thrust_n * self.debris_mass_kg / m
        } else {
            0.0
        }
    }

    /// [kg] reduced mass of the two bodies `m* = m1 m2 / (m1 + m2)`.
    pub fn reduced_mass_kg(&self) -> f32 {
        let m = self.tug_mass_kg + self.debris_mass_kg;
        if m > 0.0 {
            self.tug_mass_kg * self.debris_mass_kg / m
        } else {
            0.0
        }
    }
}

/// The plant quantities several stages share, derived once from a validated
/// configuration by [`Params::new`](crate::Params::new), which hands each stage what it
/// needs of them (they are not kept: each stage keeps its own copy).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    /// [m] the anchor geometry
    anchor: Anchor,
    /// [kg·m²] the nominal debris inertia
    inertia: DebrisInertia,
    /// [N] steady towing tension `T_n`
    nominal_tension_n: f32,
    /// [kg] reduced mass `m*`
    reduced_mass_kg: f32,
    /// [m] anchor lever `|a2|`
    lever_m: f32,
    /// [N·m/rad] pendulum stiffness `T_n |a2|`
    pendulum_stiffness_n_m: f32,
    /// [kg·m²] swing moment `J⊥` about the axes perpendicular to `â2`
    swing_moment_kg_m2: f32,
    /// [N·m·s] critical damping `2√(T_n |a2| J⊥)`
    critical_damping_n_m_s: f32,
}

impl Plant {
    /// The plant of a configuration whose field rules hold (`Config::check_fields`).
    pub(crate) fn of(config: &Config) -> Result<Plant, FieldError> {
        let anchor = Anchor::of(config);
        let inertia = DebrisInertia::of(config)?;
        let nominal_tension_n = config.nominal_tension_n();
        let lever_m = anchor.a2_b2_m.norm();
        let pendulum_stiffness_n_m = nominal_tension_n * lever_m;
        let swing_moment_kg_m2 = inertia.perpendicular_moment_kg_m2(&anchor.a2_hat_b2);
        Ok(Plant {
            anchor,
            inertia,
            nominal_tension_n,
            reduced_mass_kg: config.reduced_mass_kg(),
            lever_m,
            pendulum_stiffness_n_m,
            swing_moment_kg_m2,
            critical_damping_n_m_s: 2.0
                * libm::sqrtf((pendulum_stiffness_n_m * swing_moment_kg_m2).max(0.0)),
        })
    }

    /// [m] the anchor geometry.
    pub fn anchor(&self) -> &Anchor {
        &self.anchor
    }

    /// [kg·m²] the nominal debris inertia.
    pub fn inertia(&self) -> &DebrisInertia {
        &self.inertia
    }

    /// [N] steady towing tension `T_n = F m2 / (m1 + m2)`.
    pub fn nominal_tension_n(&self) -> f32 {
        self.nominal_tension_n
    }

    /// [kg] reduced mass `m* = m1 m2 / (m1 + m2)`.
    pub fn reduced_mass_kg(&self) -> f32 {
        self.reduced_mass_kg
    }

    /// [m] anchor lever `|a2|`.
    pub fn lever_m(&self) -> f32 {
        self.lever_m
    }

    /// [N·m/rad] stiffness `T_n |a2|` of the small-angle pendulum about the towing line
    /// (also the largest tether torque on the debris at the towing tension).
    pub fn pendulum_stiffness_n_m(&self) -> f32 {
        self.pendulum_stiffness_n_m
    }

    /// [kg·m²] moment `J⊥ = (tr J − â2ᵀ J â2) / 2` of the pendulum swing.
    pub fn swing_moment_kg_m2(&self) -> f32 {
        self.swing_moment_kg_m2
    }

    /// [N·m·s] critical damping `2√(T_n |a2| J⊥)` of the small-angle pendulum (stiffness
    /// `T_n |a2|`, moment `J⊥`): the scale from which the offset and reel laws derive their
    /// damping gains, so every plant gets gains by the same rule (`docs/controller.md` §2).
    pub fn critical_damping_n_m_s(&self) -> f32 {
        self.critical_damping_n_m_s
    }
}
