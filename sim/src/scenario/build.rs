//! Building what a run needs from a validated scenario: the truth (the full model or a
//! simplified one, with its parameters, initial state and integrator), the simulated
//! devices' bench and the fault injector. Each lower layer gets only its own section or
//! parameters from here.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use tst_hal as hal;

use super::schema::{IntegratorKind, ModelKind, TetherModel};
use super::Scenario;
use crate::devices::Bench;
use crate::faults::FaultInjector;
use crate::integrate::{AdaptiveConfig, DormandPrince, Integrator, Rk4};
use crate::lumped::LumpedModel;
use crate::model::gravity::{Gravity, J2_EARTH, R_EARTH_M};
use crate::model::{
    nominal_q_ob, AdcsParams, Model, ModelParams, OrbitalFrame, RigidBody, ServoParams, State,
    StateVec, TetherParams, ThrustParams, ThrustSegment, TugOffset, WinchParams,
};
use crate::reduced::{Planar, PointPoint, PointRigid, ReducedModel, ReferenceOrbit};
use crate::truth::{FullTruth, LumpedTruth, ReducedTruth, Truth};

impl Scenario {
    /// The integrator the scenario asks for.
    pub fn integrator(&self) -> Integrator {
        let i = &self.file.integrator;
        match i.kind {
            IntegratorKind::Rk4 => Integrator::Rk4(Rk4 {
                max_step_s: i.tick_s / f64::from(i.substeps),
            }),
            IntegratorKind::Adaptive => Integrator::Adaptive(DormandPrince::new(AdaptiveConfig {
                rtol: i.rtol,
                atol: i.atol,
                max_step_s: i.tick_s,
                ..AdaptiveConfig::default()
            })),
        }
    }

    /// The gravity field.
    pub fn gravity(&self) -> Gravity {
        let o = &self.file.orbit;
        Gravity {
            mu_m3_s2: o.mu_m3_s2,
            j2: if o.j2 { J2_EARTH } else { 0.0 },
            r_eq_m: R_EARTH_M,
            gravity_gradient: o.gravity_gradient,
        }
    }

    /// The physical parameters of the truth model.
    pub fn model_params(&self) -> ModelParams {
        let f = &self.file;
        let body = |m: f64, j: &[[f64; 3]; 3]| {
            // validated: symmetric positive definite, hence invertible
            RigidBody::new(m, mat3(j)).unwrap_or(RigidBody {
                mass_kg: m,
                inertia_kg_m2: Matrix3::identity(),
                inertia_inv: Matrix3::identity(),
            })
        };
        let (tug_offset_axes_b1, tug_offset) = match &f.tug.offset {
            None => ([Vector3::y(), Vector3::z()], TugOffset::Fixed),
            Some(o) => (
                [v3(&o.axes_b1[0]), v3(&o.axes_b1[1])],
                if o.actuated {
                    TugOffset::Actuated(ServoParams {
                        tau_s: o.tau_s,
                        max_rate_m_s: o.max_rate_m_s,
                        travel_m: o.travel_m,
                    })
                } else {
                    TugOffset::Fixed
                },
            ),
        };
        let adcs = f.tug.adcs.enabled.then(|| AdcsParams {
            kp_n_m: f.tug.adcs.kp_n_m,
            kd_n_m_s: f.tug.adcs.kd_n_m_s,
            max_torque_n_m: f.tug.adcs.max_torque_n_m,
            q_ob1_target: nominal_q_ob(),
        });
        ModelParams {
            gravity: self.gravity(),
            tug: body(f.tug.mass_kg, &f.tug.inertia_kg_m2),
            debris: body(f.debris.mass_kg, &f.debris.inertia_kg_m2),
            tug_anchor_b1_m: v3(&f.tug.anchor_b1_m),
            tug_offset_axes_b1,
            tug_offset,
            anchor_b2_m: v3(&f.debris.anchor_b2_m),
            offset_axes_b2: [v3(&f.offset.axes_b2[0]), v3(&f.offset.axes_b2[1])],
            offset: ServoParams {
                tau_s: f.offset.tau_s,
                max_rate_m_s: f.offset.max_rate_m_s,
                travel_m: f.offset.travel_m,
            },
            tether: TetherParams {
                ea_n: f.tether.ea_n,
                damping_n_s: f.tether.damping_n_s,
                break_n: f.tether.break_n,
            },
            winch: WinchParams {
                tau_s: f.winch.tau_s,
                max_rate_m_s: f.winch.max_rate_m_s,
                max_accel_m_s2: f.winch.max_accel_m_s2,
                min_length_m: f.winch.min_length_m,
                max_length_m: f.winch.max_length_m,
            },
            thrust: ThrustParams {
                axis_b1: v3(&f.tug.thrust.axis_b1).normalize(),
                default_n: f.tug.thrust.thrust_n,
                schedule: f
                    .tug
                    .thrust
                    .schedule
                    .iter()
                    .map(|s| ThrustSegment {
                        start_s: s.start_s,
                        end_s: s.end_s,
                        thrust_n: s.thrust_n,
                        end_thrust_n: s.end_thrust_n.unwrap_or(s.thrust_n),
                    })
                    .collect(),
            },
            adcs,
        }
    }

    /// The initial state (SPEC §5): centre of mass on the circular orbit, both bodies at
    /// the nominal attitude (`x_B = −y_O`, `z_B = z_O`) times their tilt, the tug ahead
    /// along `−y_O`, the anchor-to-anchor vector along `−y_O` with the static stretch of
    /// the nominal tension (thrust share plus the centripetal load of any system rotation),
    /// both bodies moving with the orbital frame plus their own rates.
    pub fn initial_state(&self) -> StateVec {
        let f = &self.file;
        self.initial_state_with_anchors(&v3(&f.tug.anchor_b1_m), &v3(&f.debris.anchor_b2_m))
    }

    /// [`Scenario::initial_state`] with the tether anchors `a1` (in `B1`) and `a2` (in
    /// `B2`) of a model's limit instead of the file's (a point body has no lever).
    fn initial_state_with_anchors(
        &self,
        anchor_b1_m: &Vector3<f64>,
        anchor_b2_m: &Vector3<f64>,
    ) -> StateVec {
        let f = &self.file;
        let o = &f.orbit;
        let (m1, m2) = (f.tug.mass_kg, f.debris.mass_kg);
        let mt = m1 + m2;
        let (rc, vc) = if o.mu_m3_s2 == 0.0 {
            (Vector3::zeros(), Vector3::zeros())
        } else {
            let r = R_EARTH_M + o.altitude_km * 1e3;
            let v = (o.mu_m3_s2 / r).sqrt();
            let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), o.raan_deg.to_radians())
                * Rotation3::from_axis_angle(&Vector3::x_axis(), o.inclination_deg.to_radians())
                * Rotation3::from_axis_angle(&Vector3::z_axis(), o.arg_latitude_deg.to_radians());
            (
                rot * Vector3::new(r, 0.0, 0.0),
                rot * Vector3::new(0.0, v, 0.0),
            )
        };
        let (q_no, omega_on_n) =
            match OrbitalFrame::from_rv(&rc, &vc, &self.gravity().acceleration(&rc)) {
                Some(fr) => (fr.q_no, fr.omega_on_n),
                None => (UnitQuaternion::identity(), Vector3::zeros()),
            };
        let y_o = q_no * Vector3::y();
        let q_nb1 = q_no * nominal_q_ob() * tilt(&f.tug.initial_tilt_deg);
        let q_nb2 = q_no * nominal_q_ob() * tilt(&f.debris.initial_tilt_deg);
        let omega_sys_n = q_no * v3(&f.initial.system_rate_deg_s).map(f64::to_radians);

        let p1_n = q_nb1 * anchor_b1_m;
        let p2_n = q_nb2 * anchor_b2_m;
        let l0 = f.tether.length_m;
        let span = if f.tether.initial_slack_m > 0.0 {
            l0 - f.tether.initial_slack_m
        } else {
            // nominal tension: thrust share plus the centripetal load of the system rotation
            let m_star = m1 * m2 / mt;
            let w_perp = omega_sys_n - y_o * y_o.dot(&omega_sys_n);
            let t_n = self.nominal_tension_n() + m_star * w_perp.norm_squared() * l0;
            l0 * (1.0 + t_n / f.tether.ea_n)
        };
        // P1 − P2 = −span·y_O ⇒ r1 − r2 = −span·y_O − p1 + p2
        let d = -y_o * span - p1_n + p2_n;
        let r1 = rc + d * (m2 / mt);
        let r2 = rc - d * (m1 / mt);
        let w_frame = omega_on_n + omega_sys_n;
        let v1 = vc + w_frame.cross(&(r1 - rc));
        let v2 = vc + w_frame.cross(&(r2 - rc));
        let w1 = q_nb1.inverse_transform_vector(&w_frame)
            + v3(&f.tug.initial_rate_deg_s).map(f64::to_radians);
        let w2 = q_nb2.inverse_transform_vector(&w_frame)
            + v3(&f.debris.initial_rate_deg_s).map(f64::to_radians);
        let (tug_offset, _) = match &f.tug.offset {
            Some(t) => (t.initial_m, ()),
            None => ([0.0; 2], ()),
        };
        State {
            r1,
            v1,
            q1: *q_nb1.quaternion(),
            w1,
            r2,
            v2,
            q2: *q_nb2.quaternion(),
            w2,
            len: l0,
            len_rate: 0.0,
            offset: [0.0; 2],
            offset_rate: [0.0; 2],
            tug_offset,
            tug_offset_rate: [0.0; 2],
        }
        .to_vec()
    }

    /// The truth the scenario asks for (`model = ...`) at its initial state. A simplified
    /// model starts from the scenario's initial state built with its limit's geometry (a
    /// point body has no lever: the span at rest is then the centre-of-mass separation,
    /// stretched by the nominal tension).
    pub fn truth(&self) -> Box<dyn Truth> {
        if let (TetherModel::Lumped, Some(nodes), Some(rho)) = (
            self.file.tether.model,
            self.file.tether.nodes,
            self.file.tether.linear_density_kg_m,
        ) {
            if let Some(t) = self.lumped_truth(nodes, rho) {
                return t;
            }
        }
        match self.file.model {
            ModelKind::Full => Box::new(FullTruth::new(
                Model::new(self.model_params()),
                self.initial_state(),
                self.integrator(),
            )),
            ModelKind::PointPoint => self.reduced_truth(PointPoint::new),
            ModelKind::PointRigid => self.reduced_truth(PointRigid::new),
            ModelKind::Planar => self.reduced_truth(Planar::new),
        }
    }

    /// The full model with a lumped tether of `nodes` beads (one of
    /// [`LUMPED_NODES`](super::validate::LUMPED_NODES), each its own state size) and density
    /// `rho_kg_m`; `None` for a node count without a compiled size (validation refuses it).
    fn lumped_truth(&self, nodes: u32, rho_kg_m: f64) -> Option<Box<dyn Truth>> {
        macro_rules! sizes {
            ($($n:literal => $d:literal, $e:literal;)*) => {
                match nodes {
                    $($n => {
                        let model = LumpedModel::<$d, $e>::new(
                            Model::new(self.model_params()),
                            rho_kg_m,
                            self.file.tether.length_m,
                        )?;
                        Some(Box::new(LumpedTruth::new(
                            model,
                            &self.initial_state(),
                            self.integrator(),
                        )) as Box<dyn Truth>)
                    })*
                    _ => None,
                }
            };
        }
        // D = 32 + 6 N, E = 2 (N + 1) + 3
        sizes! {
            1 => 38, 7; 2 => 44, 9; 3 => 50, 11; 4 => 56, 13; 5 => 62, 15; 6 => 68, 17;
            7 => 74, 19; 8 => 80, 21; 9 => 86, 23; 10 => 92, 25; 11 => 98, 27;
            12 => 104, 29; 16 => 128, 37; 20 => 152, 45; 24 => 176, 53;
        }
    }

    fn reduced_truth<M: ReducedModel<D> + 'static, const D: usize>(
        &self,
        make: impl Fn(ModelParams, ReferenceOrbit) -> M,
    ) -> Box<dyn Truth> {
        let params = self.model_params();
        let probe = make(
            params.clone(),
            ReferenceOrbit::of_full(&params, &self.initial_state(), 0.0),
        );
        let limit = probe.limit_params();
        let y0 = self.initial_state_with_anchors(&limit.tug_anchor_b1_m, &limit.anchor_b2_m);
        let model = make(params.clone(), ReferenceOrbit::of_full(&params, &y0, 0.0));
        Box::new(ReducedTruth::new(model, &y0, 0.0, self.integrator()))
    }

    /// The simulated devices' shared bench, its random streams derived from `seed`: the
    /// sensors section, the control tick and the drives' readback limits.
    pub fn bench(&self, seed: u64) -> Bench {
        let f = &self.file;
        let winch = hal::WinchLimits {
            max_rate_m_s: f.winch.max_rate_m_s as f32,
            max_accel_m_s2: f.winch.max_accel_m_s2 as f32,
            min_length_m: f.winch.min_length_m as f32,
            max_length_m: f.winch.max_length_m as f32,
        };
        let offset = hal::OffsetLimits {
            travel_m: f.offset.travel_m as f32,
            max_rate_m_s: f.offset.max_rate_m_s as f32,
        };
        Bench::new(&f.sensors, f.integrator.tick_s, winch, offset, seed)
    }

    /// The injector of the scenario's `[[faults]]`, its random stream derived from `seed`.
    pub fn fault_injector(&self, seed: u64) -> FaultInjector {
        FaultInjector::new(&self.file.faults, seed)
    }
}

/// Rotation of z-y-x (yaw, pitch, roll) body angles in degrees.
fn tilt(deg: &[f64; 3]) -> UnitQuaternion<f64> {
    let [yaw, pitch, roll] = deg.map(f64::to_radians);
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll)
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn mat3(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}
