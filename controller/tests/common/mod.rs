//! Test support: a deterministic PRNG and an independent f64 truth plant.
//!
//! The plant is a point–rigid tow model written separately from the controller (f64,
//! its own quaternion algebra): the debris is a rigid body, the tether direction `e` is
//! fixed in `N` (long tether, `N = O`, no orbit rate), the span follows the relative
//! CM motion `m* ẍ = T_n − T` plus the anchor projection, the tether is Kelvin–Voigt and
//! unilateral, the winch and the offset stage are the SPEC §3 servos.
#![allow(dead_code, clippy::indexing_slicing)]

use nalgebra::Vector3;
use tst_controller::{Inputs, OffsetLaw, Outputs};
use tst_hal::*;

pub const DEG: f64 = std::f64::consts::PI / 180.0;

/// xorshift64* with Box–Muller normals.
pub struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    pub fn f32_garbage(&mut self) -> f32 {
        match self.next_u64() % 8 {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => (self.normal() * 1e30) as f32,
            4 => 0.0,
            _ => (self.normal() * 10.0) as f32,
        }
    }
}

pub type V3 = [f64; 3];
pub type Q = [f64; 4];

pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
pub fn matv(m: &[[f64; 3]; 3], v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
pub fn qmul(a: Q, b: Q) -> Q {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}
pub fn qconj(a: Q) -> Q {
    [a[0], -a[1], -a[2], -a[3]]
}
pub fn qnorm(a: Q) -> Q {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3]).sqrt();
    [a[0] / n, a[1] / n, a[2] / n, a[3] / n]
}
/// Rotate body vector into the frame `q` maps to.
pub fn qrot(q: Q, v: V3) -> V3 {
    let p = qmul(qmul(q, [0.0, v[0], v[1], v[2]]), qconj(q));
    [p[1], p[2], p[3]]
}
pub fn qexp(phi: V3) -> Q {
    let a = norm(phi);
    if a < 1e-12 {
        return qnorm([1.0, 0.5 * phi[0], 0.5 * phi[1], 0.5 * phi[2]]);
    }
    let s = (0.5 * a).sin() / a;
    [(0.5 * a).cos(), s * phi[0], s * phi[1], s * phi[2]]
}
/// Angle of the rotation `conj(a) b` [rad].
pub fn qangle(a: Q, b: Q) -> f64 {
    let d = qmul(qconj(a), b);
    2.0 * (d[1] * d[1] + d[2] * d[2] + d[3] * d[3])
        .sqrt()
        .atan2(d[0].abs())
}
pub fn f32q(q: Q) -> [f32; 4] {
    [q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32]
}
pub fn f32v(v: V3) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// Attitude with `x_B = −y_N`, `z_B = z_N` (rotation of −90° about `z`).
pub fn q_tow() -> Q {
    let h = -45.0 * DEG;
    [h.cos(), 0.0, 0.0, h.sin()]
}

pub struct PlantParams {
    pub j: [[f64; 3]; 3],
    pub m1: f64,
    pub m2: f64,
    pub thrust: f64,
    pub ea: f64,
    pub c_damp: f64,
    pub a1: V3,
    pub a2: V3,
    pub tau_w: f64,
    pub a_w: f64,
    pub v_w: f64,
    pub l_min: f64,
    pub l_max: f64,
    pub tau_off: f64,
    pub v_off: f64,
    pub travel: f64,
}

impl PlantParams {
    pub fn record() -> PlantParams {
        let mstar = 400.0;
        PlantParams {
            j: [[900.0, 5.0, -3.0], [5.0, 1300.0, 4.0], [-3.0, 4.0, 1100.0]],
            m1: 600.0,
            m2: 1200.0,
            thrust: 20.0,
            ea: 5.0e4,
            c_damp: 2.0 * 0.05 * (5.0e4f64 / 50.0 * mstar).sqrt() * 50.0,
            a1: [-1.0, 0.0, 0.0],
            a2: [1.2, 0.0, 0.0],
            tau_w: 0.2,
            a_w: 0.5,
            v_w: 0.5,
            l_min: 20.0,
            l_max: 100.0,
            tau_off: 0.5,
            v_off: 0.1,
            travel: 0.5,
        }
    }
    pub fn tn(&self) -> f64 {
        self.thrust * self.m2 / (self.m1 + self.m2)
    }
    pub fn mstar(&self) -> f64 {
        self.m1 * self.m2 / (self.m1 + self.m2)
    }
}

#[derive(Clone, Copy)]
pub struct PlantState {
    pub q2: Q,
    pub w2: V3,
    pub x: f64,
    pub xd: f64,
    pub l: f64,
    pub ld: f64,
    pub du: f64,
    pub dv: f64,
}

pub struct Plant {
    pub p: PlantParams,
    pub s: PlantState,
    pub q1: Q,
    pub e_n: V3,
    pub t: f64,
    pub cmd_rate: f64,
    pub cmd_u: f64,
    pub cmd_v: f64,
    pub jinv: [[f64; 3]; 3],
    /// extra body torque on the debris (tests of the estimator)
    pub extra_torque: V3,
    /// constant tension override (None = tether model)
    pub fixed_tension: Option<f64>,
}

fn inv3(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let [[a, b, c], [d, e, f], [g, h, i]] = *m;
    let det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    [
        [
            (e * i - f * h) / det,
            (c * h - b * i) / det,
            (b * f - c * e) / det,
        ],
        [
            (f * g - d * i) / det,
            (a * i - c * g) / det,
            (c * d - a * f) / det,
        ],
        [
            (d * h - e * g) / det,
            (b * g - a * h) / det,
            (a * e - b * d) / det,
        ],
    ]
}

impl Plant {
    /// Record initial state with the debris rate `w_deg_s` relative to `O` (= N here).
    pub fn new(p: PlantParams, w_deg_s: V3) -> Plant {
        let l0 = 50.0;
        let tn = p.tn();
        let jinv = inv3(&p.j);
        // Span = x + e·R1a1 − e·R2p2 = x − 1 − 1.2 at alignment; static stretch of T_n.
        let span = l0 * (1.0 + tn / p.ea);
        let x = span + 1.0 + 1.2;
        Plant {
            s: PlantState {
                q2: q_tow(),
                w2: scale(w_deg_s, DEG),
                x,
                xd: 0.0,
                l: l0,
                ld: 0.0,
                du: 0.0,
                dv: 0.0,
            },
            p,
            q1: q_tow(),
            e_n: [0.0, -1.0, 0.0],
            t: 0.0,
            cmd_rate: 0.0,
            cmd_u: 0.0,
            cmd_v: 0.0,
            jinv,
            extra_torque: [0.0; 3],
            fixed_tension: None,
        }
    }

    pub fn p2(&self, s: &PlantState) -> V3 {
        [self.p.a2[0], self.p.a2[1] + s.du, self.p.a2[2] + s.dv]
    }

    fn span(&self, s: &PlantState) -> (f64, f64) {
        let r1a1 = qrot(self.q1, self.p.a1);
        let p2 = self.p2(s);
        let r2p2 = qrot(s.q2, p2);
        let rho = s.x + dot(self.e_n, r1a1) - dot(self.e_n, r2p2);
        // ρ̇: debris anchor velocity from rotation and offset rate.
        let v_anchor = qrot(s.q2, cross(s.w2, p2));
        let rhod = s.xd - dot(self.e_n, v_anchor);
        (rho, rhod)
    }

    pub fn tension_of(&self, s: &PlantState) -> f64 {
        if let Some(t) = self.fixed_tension {
            return t;
        }
        let (rho, rhod) = self.span(s);
        if rho <= s.l {
            return 0.0;
        }
        (self.p.ea * (rho - s.l) / s.l + self.p.c_damp * (rhod * s.l - rho * s.ld) / (s.l * s.l))
            .max(0.0)
    }

    pub fn tension(&self) -> f64 {
        self.tension_of(&self.s)
    }

    fn deriv(&self, s: &PlantState) -> (Q, V3, f64, f64, f64) {
        let t = self.tension_of(s);
        let e_b2 = qrot(qconj(s.q2), self.e_n);
        let tau = add(scale(cross(self.p2(s), e_b2), t), self.extra_torque);
        let jw = matv(&self.p.j, s.w2);
        let wd = matv(&self.jinv, sub(tau, cross(s.w2, jw)));
        let qd = qmul(s.q2, [0.0, s.w2[0], s.w2[1], s.w2[2]]);
        let qd = [0.5 * qd[0], 0.5 * qd[1], 0.5 * qd[2], 0.5 * qd[3]];
        let xdd = (self.p.tn() - t) / self.p.mstar();
        let cmd = self.cmd_rate.clamp(-self.p.v_w, self.p.v_w);
        let mut ldd = ((cmd - s.ld) / self.p.tau_w).clamp(-self.p.a_w, self.p.a_w);
        if (s.l <= self.p.l_min && s.ld + ldd * 1e-3 < 0.0)
            || (s.l >= self.p.l_max && s.ld + ldd * 1e-3 > 0.0)
        {
            ldd = -s.ld / 1e-2;
        }
        (qd, wd, xdd, ldd, t)
    }

    /// Advance `dt` with RK4 sub-steps of `h` (commands held).
    pub fn advance(&mut self, dt: f64, h: f64) {
        let n = (dt / h).round().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let s0 = self.s;
            let f = |pl: &Plant, s: &PlantState| pl.deriv(s);
            let step = |s: &PlantState, k: &(Q, V3, f64, f64, f64), stage: &PlantState, hh: f64| {
                PlantState {
                    q2: [
                        s.q2[0] + k.0[0] * hh,
                        s.q2[1] + k.0[1] * hh,
                        s.q2[2] + k.0[2] * hh,
                        s.q2[3] + k.0[3] * hh,
                    ],
                    w2: add(s.w2, scale(k.1, hh)),
                    x: s.x + stage.xd * hh,
                    xd: s.xd + k.2 * hh,
                    l: s.l + stage.ld * hh,
                    ld: s.ld + k.3 * hh,
                    ..*s
                }
            };
            let k1 = f(self, &s0);
            let s1 = step(&s0, &k1, &s0, 0.5 * h);
            let k2 = f(self, &s1);
            let s2 = step(&s0, &k2, &s1, 0.5 * h);
            let k3 = f(self, &s2);
            let s3 = step(&s0, &k3, &s2, h);
            let k4 = f(self, &s3);
            let mut s = s0;
            for i in 0..4 {
                s.q2[i] += h / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i]);
            }
            s.q2 = qnorm(s.q2);
            s.w2 = add(
                s0.w2,
                scale(
                    add(add(k1.1, scale(k2.1, 2.0)), add(scale(k3.1, 2.0), k4.1)),
                    h / 6.0,
                ),
            );
            s.xd = s0.xd + h / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2);
            s.x = s0.x + h / 6.0 * (s0.xd + 2.0 * s1.xd + 2.0 * s2.xd + s3.xd);
            s.ld = (s0.ld + h / 6.0 * (k1.3 + 2.0 * k2.3 + 2.0 * k3.3 + k4.3))
                .clamp(-self.p.v_w, self.p.v_w);
            s.l = (s0.l + h / 6.0 * (s0.ld + 2.0 * s1.ld + 2.0 * s2.ld + s3.ld))
                .clamp(self.p.l_min, self.p.l_max);
            // Offset servo (first order, rate-limited), explicit Euler is fine at this h.
            let vu = ((self.cmd_u - s0.du) / self.p.tau_off).clamp(-self.p.v_off, self.p.v_off);
            let vv = ((self.cmd_v - s0.dv) / self.p.tau_off).clamp(-self.p.v_off, self.p.v_off);
            s.du = (s0.du + vu * h).clamp(-self.p.travel, self.p.travel);
            s.dv = (s0.dv + vv * h).clamp(-self.p.travel, self.p.travel);
            self.s = s;
            self.t += h;
        }
    }

    pub fn apply(&mut self, out: &Outputs) {
        self.cmd_rate = out.reel_rate_cmd_m_s as f64;
        self.cmd_u = out.offset_cmd_u_m as f64;
        self.cmd_v = out.offset_cmd_v_m as f64;
    }

    /// Debris rate relative to O (= N) perpendicular and parallel to e, and anchor angle.
    pub fn measures(&self) -> (f64, f64, f64) {
        let e_b2 = qrot(qconj(self.s.q2), self.e_n);
        let w = self.s.w2;
        let par = dot(w, e_b2);
        let perp = norm(sub(w, scale(e_b2, par)));
        let p2 = self.p2(&self.s);
        let ang = norm(cross(p2, e_b2)).atan2(dot(p2, e_b2));
        (perp, par, ang)
    }
}

/// Sensor models feeding the controller from the plant.
pub struct Sensors {
    pub rng: Rng,
    pub pose_sigma: f64,
    pub pose_outlier_prob: f64,
    pub pose_period_us: u64,
    pub pose_dropout: Option<(f64, f64)>,
    pub dir_sigma: f64,
    pub tension_sigma: f64,
    pub last_pose: RelativePoseSample,
    pub last_pose_us: Option<u64>,
}

impl Sensors {
    pub fn new(seed: u64) -> Sensors {
        Sensors {
            rng: Rng::new(seed),
            pose_sigma: 1.0 * DEG,
            pose_outlier_prob: 0.1,
            pose_period_us: 200_000,
            pose_dropout: None,
            dir_sigma: 0.3 * DEG,
            tension_sigma: 0.5,
            last_pose: RelativePoseSample::default(),
            last_pose_us: None,
        }
    }

    fn noisy_rot(&mut self, sigma: f64) -> Q {
        qexp([
            self.rng.normal() * sigma,
            self.rng.normal() * sigma,
            self.rng.normal() * sigma,
        ])
    }

    pub fn pose(&mut self, pl: &Plant, t_us: u64) -> RelativePoseSample {
        let due = match self.last_pose_us {
            None => true,
            Some(t) => t_us >= t + self.pose_period_us,
        };
        let tsec = t_us as f64 * 1e-6;
        let dropped = matches!(self.pose_dropout, Some((a, b)) if tsec >= a && tsec < b);
        if due && !dropped {
            let mut q_b1b2 = qmul(qconj(pl.q1), pl.s.q2);
            if self.rng.uniform() < self.pose_outlier_prob {
                // Wild outlier: a random attitude error of 10..180°.
                let ang = (10.0 + 170.0 * self.rng.uniform()) * DEG;
                let ax = [self.rng.normal(), self.rng.normal(), self.rng.normal()];
                q_b1b2 = qmul(q_b1b2, qexp(scale(ax, ang / norm(ax))));
            } else {
                q_b1b2 = qmul(q_b1b2, self.noisy_rot(self.pose_sigma));
            }
            // r_b1: debris CM relative to tug CM in B1 (CM separation along −e).
            let r_n = scale(pl.e_n, -pl.s.x);
            let r_b1 = qrot(qconj(pl.q1), r_n);
            self.last_pose = RelativePoseSample {
                t_us,
                q_b1b2: f32q(qnorm(q_b1b2)),
                r_b1_m: f32v(r_b1),
                valid: true,
            };
            self.last_pose_us = Some(t_us);
        }
        self.last_pose
    }

    pub fn inputs(&mut self, pl: &Plant, t_us: u64) -> Inputs {
        let u_b1 = qrot(qconj(pl.q1), scale(pl.e_n, -1.0));
        let u_b1 = qrot(self.noisy_rot(self.dir_sigma), u_b1);
        let t = pl.tension();
        Inputs {
            t_us,
            tug: TugAttitudeSample {
                t_us,
                q_nb1: f32q(pl.q1),
                omega_b1_rad_s: [0.0; 3],
                omega_on_n_rad_s: [0.0; 3],
                valid: true,
            },
            pose: self.pose(pl, t_us),
            tension: TensionSample {
                t_us,
                tension_n: (t + self.rng.normal() * self.tension_sigma).max(0.0) as f32,
                valid: true,
            },
            direction: TetherDirectionSample {
                t_us,
                u_b1: f32v(u_b1),
                valid: t > 0.0,
            },
            winch: WinchReading {
                t_us,
                length_m: pl.s.l as f32,
                rate_m_s: pl.s.ld as f32,
                faults: WinchFaults {
                    at_min_stop: pl.s.l <= pl.p.l_min,
                    at_max_stop: pl.s.l >= pl.p.l_max,
                    ..Default::default()
                },
            },
            offset: OffsetReading {
                t_us,
                u_m: pl.s.du as f32,
                v_m: pl.s.dv as f32,
                faults: OffsetFaults::default(),
            },
            offset_travel_m: Some(pl.p.travel as f32),
            read_errors: Default::default(),
            last_write: Default::default(),
            command: None,
        }
    }
}

/// A set of healthy inputs at time `t_us` with the debris aligned and at rest.
pub fn healthy_inputs(t_us: u64, pose_t_us: u64) -> Inputs {
    let pl = Plant::new(PlantParams::record(), [0.0; 3]);
    let mut s = Sensors::new(1);
    s.pose_outlier_prob = 0.0;
    let mut inp = s.inputs(&pl, t_us);
    inp.pose.t_us = pose_t_us;
    inp
}

/// The offset law without its stage state: desired torque → least squares → travel and
/// rate limit against `prev` (its limiter without the acceleration limit, as in Safe).
pub fn offset_command(
    l: &OffsetLaw,
    prev: (f32, f32),
    w: &Vector3<f32>,
    e: &Vector3<f32>,
    t: f32,
) -> ((f32, f32), Vector3<f32>) {
    let (target, tau) = l.target(w, e, t);
    (l.limit(prev, target), tau)
}

/// The closed loop of the controller and the truth plant, one tick at a time, with the
/// previous tick's writes reported as a runner reports them (`Inputs::last_write`).
pub struct ClosedLoop {
    pub ctl: tst_controller::Controller,
    pub pl: Plant,
    pub sn: Sensors,
    /// ticks stepped
    pub k: u64,
    pub last_write: tst_controller::WriteReport,
}

impl ClosedLoop {
    /// The record case (or the rate `w0_deg_s`) with `config`.
    pub fn new(config: tst_controller::Config, w0_deg_s: V3, seed: u64) -> ClosedLoop {
        ClosedLoop {
            ctl: tst_controller::Controller::new(config).expect("config"),
            pl: Plant::new(PlantParams::record(), w0_deg_s),
            sn: Sensors::new(seed),
            k: 0,
            last_write: tst_controller::WriteReport {
                held_known: true,
                ..Default::default()
            },
        }
    }

    /// The scenario of record.
    pub fn record(seed: u64) -> ClosedLoop {
        ClosedLoop::new(
            tst_controller::Config::scenario_of_record(),
            [0.3, 4.0, -2.0],
            seed,
        )
    }

    /// [s] time of the next tick.
    pub fn t_s(&self) -> f64 {
        self.k as f64 * 0.1
    }

    /// One tick without faults.
    pub fn step(&mut self) -> Outputs {
        self.step_with(|_, _| {}, |_| Default::default(), |_, _| {})
    }

    /// One tick: `inputs` may corrupt what the controller reads; `writes` says which
    /// command writes fail (the device keeps the command it held); `drive` may then change
    /// what the plant's drives do (a drive that ignores its command).
    pub fn step_with(
        &mut self,
        inputs: impl FnOnce(f64, &mut Inputs),
        writes: impl FnOnce(f64) -> tst_controller::WriteErrors,
        drive: impl FnOnce(f64, &mut Plant),
    ) -> Outputs {
        let t = self.t_s();
        let mut inp = self.sn.inputs(&self.pl, self.k * 100_000);
        inp.last_write = self.last_write;
        inputs(t, &mut inp);
        let out = self.ctl.step(&inp);
        let errors = writes(t);
        if errors.winch.is_none() {
            self.pl.cmd_rate = out.reel_rate_cmd_m_s as f64;
        }
        if errors.offset.is_none() {
            self.pl.cmd_u = out.offset_cmd_u_m as f64;
            self.pl.cmd_v = out.offset_cmd_v_m as f64;
        }
        self.last_write = tst_controller::WriteReport {
            errors,
            held_known: true,
            reel_rate_m_s: self.pl.cmd_rate as f32,
            offset_u_m: self.pl.cmd_u as f32,
            offset_v_m: self.pl.cmd_v as f32,
        };
        drive(t, &mut self.pl);
        self.pl.advance(0.1, 0.01);
        self.k += 1;
        out
    }

    /// Run until `t_end_s` without faults, returning the outputs.
    pub fn run_to(&mut self, t_end_s: f64) -> Vec<Outputs> {
        let mut outs = Vec::new();
        while self.t_s() < t_end_s - 1e-9 {
            outs.push(self.step());
        }
        outs
    }
}

/// [s] time of the first output of `outs` (tick `k` at `k·0.1 s + t0_s`) for which `f` holds.
pub fn first_time(outs: &[Outputs], t0_s: f64, f: impl Fn(&Outputs) -> bool) -> Option<f64> {
    outs.iter().position(f).map(|i| t0_s + i as f64 * 0.1)
}
