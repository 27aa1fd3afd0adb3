//! Dynamics analysis (`tst-sim analyze`): the towing equilibrium of a scenario, the
//! linearisation of the full model about it, and its modes (`docs/analysis.md`).
//!
//! The linearisation is numerical: central finite differences of the full model's own
//! right-hand side ([`crate::model::Model`]), mapped into 18 relative coordinates in the
//! system's orbital frame `O` — `r = r1 − r2` and its rate (6), each body's small
//! rotation from its equilibrium attitude and its rate relative to `O` (6 + 6). Using the
//! truth model itself (rather than a hand-derived Jacobian of a simplified model) means
//! the predictions carry every term the simulation has — lever arms, ADCS gains and
//! limits, gravity gradient, products of inertia, the tether damping — and nothing can be
//! lost in a derivation. The winch and the offset are held (the `hold` policy).

use std::path::{Path, PathBuf};

use nalgebra::{Complex, SMatrix, SVector, SymmetricEigen, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::model::{Model, OrbitalFrame, State, StateVec};
use crate::scenario::Scenario;

/// Dimension of the relative coordinates.
pub const N_REL: usize = 18;
type X = SVector<f64, N_REL>;
type A = SMatrix<f64, N_REL, N_REL>;

/// [1/s] growth rates below this are reported as neutral: the finite-difference
/// Jacobian's round-off (absolute positions near 7·10⁶ m differenced over 1 mm) is of
/// order 10⁻⁶ s⁻¹ on the eigenvalues.
pub const NEUTRAL_GROWTH_1_S: f64 = 1e-5;

/// Which side of the debris the anchor is on at the equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AnchorSide {
    /// `p2` toward the tug (`p2 ∥ e`): the pendulum hangs
    TugSide,
    /// `p2` away from the tug (the debris turned 180° about `z_B2`): the inverted pendulum
    FarSide,
}

/// One mode of the linearised system.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// what moves (the degree of freedom with the largest share of the modal kinetic energy)
    pub name: String,
    /// [-] share of the modal kinetic energy in that degree of freedom
    pub energy_share: f64,
    /// [1/s] eigenvalues of the mode (one of each conjugate pair), as `[re, im]`
    pub eigenvalues: Vec<[f64; 2]>,
    /// [rad/s] natural frequency `ω_n` (`|λ|` of a pair; `√(λ1 λ2)` of two real roots)
    pub natural_frequency_rad_s: f64,
    /// [rad/s] damped frequency `|Im λ|` (0 for real roots)
    pub damped_frequency_rad_s: f64,
    /// [s] period `2π/|Im λ|` (`None` for real roots)
    pub period_s: Option<f64>,
    /// [-] damping ratio `ζ` (`−Re λ/|λ|`; `−(λ1+λ2)/(2ω_n)` of two real roots; negative
    /// when it grows)
    pub damping_ratio: f64,
    /// [1/s] largest real part
    pub growth_rate_1_s: f64,
    /// [-] no root grows faster than [`NEUTRAL_GROWTH_1_S`]
    pub stable: bool,
}

/// The analysis of one equilibrium configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Configuration {
    /// which configuration
    pub anchor_side: AnchorSide,
    /// [-] every mode stable
    pub stable: bool,
    /// [-] every mode the tether acts on stable (all but the debris roll about the towing
    /// line, which only the gravity gradient restores)
    pub tether_modes_stable: bool,
    /// [1/s] largest real part of any eigenvalue
    pub max_growth_rate_1_s: f64,
    /// [N] tension at the equilibrium
    pub tension_n: f64,
    /// [m] anchor-to-anchor span at the equilibrium
    pub span_m: f64,
    /// [-] `|ẋ|` left at the equilibrium after the Newton refinement (mixed units)
    pub residual: f64,
    /// the modes, slowest first
    pub modes: Vec<Mode>,
}

/// Closed-form estimates to set beside the linearisation (`docs/analysis.md`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimates {
    /// [rad/s] `√(T |a2| / J_k)` about the debris principal axes perpendicular to the tow
    /// (SPEC §3.2), sorted as the principal moments descending
    pub pendulum_rad_s: Vec<f64>,
    /// [rad/s] `√(T |a2| (1 + |a2|/ρ_t) / J_k)`: the same with the lateral tether pull of
    /// a finite span `ρ_t` (`docs/analysis.md` §3)
    pub pendulum_finite_span_rad_s: Vec<f64>,
    /// [rad/s] `√(EA/(l m*))`, the axial mode of two mass points
    pub axial_rad_s: f64,
    /// [rad/s] `√(F/(m1 ρ) − 3n²)`, the dumbbell's in-plane swing
    pub swing_in_plane_rad_s: f64,
    /// [rad/s] `√(F/(m1 ρ) + n²)`, the dumbbell's out-of-plane swing
    pub swing_out_of_plane_rad_s: f64,
    /// [rad/s] `√(F/(m1 (ρ_t + |a2|)) · k_p/(k_p + T|a1|))`: the swing with the debris
    /// following the tether and the tug's thrust turned by the tether pull on its lever
    pub swing_rigid_rad_s: f64,
    /// [1/s] `n √(4 (J_radial − J_normal)/J_tow)`: gravity-gradient divergence of the
    /// debris roll about the towing line (0 when it librates)
    pub debris_roll_growth_1_s: f64,
    /// [rad/s] `√(k_p/J_x)`, the tug roll under its ADCS about the towing line
    pub tug_roll_rad_s: f64,
}

/// The whole analysis of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// scenario name
    pub scenario: String,
    /// [N] steady towing tension `T_n = F m2/(m1 + m2)`
    pub nominal_tension_n: f64,
    /// [N] thrust
    pub thrust_n: f64,
    /// [rad/s] orbital rate of the system's orbit
    pub mean_motion_rad_s: f64,
    /// both configurations
    pub configurations: Vec<Configuration>,
    /// closed-form estimates
    pub estimates: Estimates,
}

/// Why an analysis failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// The scenario variant for the equilibrium was rejected.
    #[error("equilibrium scenario: {0}")]
    Scenario(String),
    /// The tether is not taut at the equilibrium (no thrust, or slack).
    #[error("no towing equilibrium: the tether is slack (thrust {thrust_n} N)")]
    Slack {
        /// [N] thrust
        thrust_n: f64,
    },
}

/// The relative coordinates about one equilibrium full state.
struct Linearisation {
    model: Model,
    y0: StateVec,
    frame: OrbitalFrame,
    q_ob1_0: UnitQuaternion<f64>,
    q_ob2_0: UnitQuaternion<f64>,
}

impl Linearisation {
    fn new(model: Model, y0: StateVec) -> Self {
        let frame = crate::reduced::system_frame(&model.params, &y0);
        let s = State::view(&y0);
        let q_ob = |q| frame.q_no.inverse() * UnitQuaternion::from_quaternion(q);
        Self {
            q_ob1_0: q_ob(s.q1),
            q_ob2_0: q_ob(s.q2),
            model,
            y0,
            frame,
        }
    }

    fn masses(&self) -> (f64, f64) {
        (
            self.model.params.tug.mass_kg,
            self.model.params.debris.mass_kg,
        )
    }

    /// The full state of relative coordinates `x` (centre of mass, winch and offsets as at
    /// the equilibrium).
    fn embed(&self, x: &X) -> StateVec {
        let s0 = State::view(&self.y0);
        let (m1, m2) = self.masses();
        let mt = m1 + m2;
        let rc = (s0.r1 * m1 + s0.r2 * m2) / mt;
        let vc = (s0.v1 * m1 + s0.v2 * m2) / mt;
        let q_no = self.frame.q_no;
        let w_on = self.frame.omega_on_n;
        let v3 = |i: usize| Vector3::new(x[i], x[i + 1], x[i + 2]);
        let r_n = q_no * v3(0);
        let r_dot_n = q_no * v3(3) + w_on.cross(&r_n);
        let att = |th: Vector3<f64>, w_o: Vector3<f64>, q0: &UnitQuaternion<f64>| {
            let q_nb = q_no * UnitQuaternion::from_scaled_axis(th) * q0;
            let w_b = q_nb.inverse_transform_vector(&(w_on + q_no * w_o));
            (q_nb, w_b)
        };
        let (q1, w1) = att(v3(6), v3(9), &self.q_ob1_0);
        let (q2, w2) = att(v3(12), v3(15), &self.q_ob2_0);
        State {
            r1: rc + r_n * (m2 / mt),
            v1: vc + r_dot_n * (m2 / mt),
            q1: *q1.quaternion(),
            w1,
            r2: rc - r_n * (m1 / mt),
            v2: vc - r_dot_n * (m1 / mt),
            q2: *q2.quaternion(),
            w2,
            ..s0
        }
        .to_vec()
    }

    /// The relative coordinates of a full state (in the equilibrium's frame `O`).
    fn relative(&self, y: &StateVec) -> X {
        let s = State::view(y);
        let q_on = self.frame.q_no.inverse();
        let w_on = self.frame.omega_on_n;
        let dr = s.r1 - s.r2;
        let mut x = X::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&(q_on * dr));
        x.fixed_rows_mut::<3>(3)
            .copy_from(&(q_on * (s.v1 - s.v2 - w_on.cross(&dr))));
        let att = |q, w_b: Vector3<f64>, q0: &UnitQuaternion<f64>| {
            let q_ob = q_on * UnitQuaternion::from_quaternion(q);
            (
                (q_ob * q0.inverse()).scaled_axis(),
                q_ob * w_b - q_on * w_on,
            )
        };
        let (th1, w1) = att(s.q1, s.w1, &self.q_ob1_0);
        let (th2, w2) = att(s.q2, s.w2, &self.q_ob2_0);
        x.fixed_rows_mut::<3>(6).copy_from(&th1);
        x.fixed_rows_mut::<3>(9).copy_from(&w1);
        x.fixed_rows_mut::<3>(12).copy_from(&th2);
        x.fixed_rows_mut::<3>(15).copy_from(&w2);
        x
    }

    /// `ẋ = F(x)`: the full model's right-hand side carried into the relative coordinates
    /// (the frame's rate change, ~10⁻⁹ of the terms kept, is neglected).
    fn f(&self, x: &X) -> X {
        use crate::integrate::OdeSystem;
        let y = self.embed(x);
        let d = self.model.rhs(0.0, &y);
        let s = State::view(&y);
        let ds = State::view(&d);
        let q_on = self.frame.q_no.inverse();
        let w_o = q_on * self.frame.omega_on_n;
        let v3 = |i: usize| Vector3::new(x[i], x[i + 1], x[i + 2]);
        let v_o = v3(3);
        let dv = s.v1 - s.v2;
        let a_o = q_on * (ds.v1 - ds.v2 - self.frame.omega_on_n.cross(&dv)) - w_o.cross(&v_o);
        let rot = |th: Vector3<f64>, w: Vector3<f64>, q: nalgebra::Quaternion<f64>, wdot_b| {
            let q_ob = q_on * UnitQuaternion::from_quaternion(q);
            (w - th.cross(&w) * 0.5, q_ob * wdot_b - w_o.cross(&w))
        };
        let (th1d, w1d) = rot(v3(6), v3(9), s.q1, ds.w1);
        let (th2d, w2d) = rot(v3(12), v3(15), s.q2, ds.w2);
        let mut out = X::zeros();
        out.fixed_rows_mut::<3>(0).copy_from(&v_o);
        out.fixed_rows_mut::<3>(3).copy_from(&a_o);
        out.fixed_rows_mut::<3>(6).copy_from(&th1d);
        out.fixed_rows_mut::<3>(9).copy_from(&w1d);
        out.fixed_rows_mut::<3>(12).copy_from(&th2d);
        out.fixed_rows_mut::<3>(15).copy_from(&w2d);
        out
    }

    /// Central-difference Jacobian of [`Self::f`] at `x`.
    fn jacobian(&self, x: &X) -> A {
        // [m, m/s, rad, rad/s] steps: large enough against the round-off of absolute
        // positions, small enough that the tether stays taut and linear
        let steps = [1e-3, 1e-5, 1e-5, 1e-7, 1e-5, 1e-7];
        let mut a = A::zeros();
        for j in 0..N_REL {
            let h = steps[j / 3];
            let mut xp = *x;
            let mut xm = *x;
            xp[j] += h;
            xm[j] -= h;
            let col = (self.f(&xp) - self.f(&xm)) / (2.0 * h);
            a.set_column(j, &col);
        }
        a
    }
}

/// An eigenvector of `a` for eigenvalue `lambda`, by inverse iteration.
fn eigenvector(a: &A, lambda: Complex<f64>) -> SVector<Complex<f64>, N_REL> {
    let ac: SMatrix<Complex<f64>, N_REL, N_REL> = a.map(|v| Complex::new(v, 0.0));
    let shift = lambda
        + Complex::new(
            1e-9 * lambda.norm().max(1e-6),
            1e-9 * lambda.norm().max(1e-6),
        );
    let m = ac - SMatrix::<Complex<f64>, N_REL, N_REL>::identity() * shift;
    let lu = m.lu();
    let mut v =
        SVector::<Complex<f64>, N_REL>::from_fn(|i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..4 {
        if let Some(w) = lu.solve(&v) {
            let n = w.norm();
            if n > 0.0 && n.is_finite() {
                v = w / Complex::new(n, 0.0);
            }
        }
    }
    v
}

/// Degrees of freedom for labelling modes, each a direction in the displacement
/// coordinates (`r`, `θ1`, `θ2` of the relative state) with the inertia that weighs its
/// kinetic energy.
struct Dof {
    name: String,
    weights: X,
    inertia: f64,
    tether_acts: bool,
}

fn dofs(lin: &Linearisation) -> Vec<Dof> {
    let p = &lin.model.params;
    let (m1, m2) = lin.masses();
    let m_star = m1 * m2 / (m1 + m2);
    let mut out = Vec::new();
    let unit = |offset: usize, v: Vector3<f64>| {
        let mut w = X::zeros();
        w.fixed_rows_mut::<3>(offset).copy_from(&v);
        w
    };
    for (name, axis) in [
        (
            "tether swing in the orbital plane (along x_O)",
            Vector3::x(),
        ),
        (
            "tether axial (stretch along the towing line y_O)",
            Vector3::y(),
        ),
        ("tether swing out of the plane (along z_O)", Vector3::z()),
    ] {
        out.push(Dof {
            name: name.into(),
            weights: unit(0, axis),
            inertia: m_star,
            tether_acts: true,
        });
    }
    let j1_o = lin.q_ob1_0.to_rotation_matrix()
        * p.tug.inertia_kg_m2
        * lin.q_ob1_0.to_rotation_matrix().transpose();
    for (k, (name, axis)) in [
        ("tug attitude about the zenith x_O (ADCS)", Vector3::x()),
        ("tug roll about the towing line y_O (ADCS)", Vector3::y()),
        (
            "tug attitude about the orbit normal z_O (ADCS)",
            Vector3::z(),
        ),
    ]
    .into_iter()
    .enumerate()
    {
        out.push(Dof {
            name: name.into(),
            weights: unit(6, axis),
            inertia: j1_o[(k, k)],
            tether_acts: true,
        });
    }
    // the debris principal axes, in O
    let eig = SymmetricEigen::new(p.debris.inertia_kg_m2);
    let names = ["x_B2", "y_B2", "z_B2"];
    for k in 0..3 {
        let axis_b = eig.eigenvectors.column(k).into_owned();
        let axis_o = lin.q_ob2_0 * axis_b;
        let near = (0..3)
            .max_by(|&a, &b| axis_b[a].abs().total_cmp(&axis_b[b].abs()))
            .unwrap_or(0);
        let along_tow = axis_o.y.abs() > 0.7;
        let name = if along_tow {
            format!(
                "debris roll about the towing line (principal axis near {}, J = {:.1} kg·m², gravity gradient only)",
                names[near], eig.eigenvalues[k]
            )
        } else {
            format!(
                "debris pendulum about principal axis near {} (J = {:.1} kg·m²)",
                names[near], eig.eigenvalues[k]
            )
        };
        out.push(Dof {
            name,
            weights: unit(12, axis_o),
            inertia: eig.eigenvalues[k],
            tether_acts: !along_tow,
        });
    }
    out
}

/// Group the eigenvalues of `a` into labelled modes.
fn modes(lin: &Linearisation, a: &A) -> Vec<(Mode, bool)> {
    let eig = a.complex_eigenvalues();
    let dofs = dofs(lin);
    // (eigenvalue, energy share per degree of freedom, best (dof, share)) for one of each
    // conjugate pair
    type Tagged = (Complex<f64>, Vec<f64>, (usize, f64));
    let mut tagged: Vec<Tagged> = Vec::new();
    for lam in eig.iter().filter(|l| l.im >= 0.0) {
        let v = eigenvector(a, *lam);
        let energy: Vec<f64> = dofs
            .iter()
            .map(|d| {
                let c: Complex<f64> = (0..N_REL)
                    .map(|i| v[i] * Complex::new(d.weights[i], 0.0))
                    .sum();
                d.inertia * c.norm_sqr()
            })
            .collect();
        let total: f64 = energy.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        let share: Vec<f64> = energy.iter().map(|e| e / total).collect();
        let best = share
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or((0, 0.0), |(k, e)| (k, *e));
        tagged.push((*lam, share, best));
    }
    // Each degree of freedom holds one mode: a conjugate pair or two real roots. Assign
    // roots greedily by energy share within that capacity (an overdamped ADCS root that
    // also moves the tether goes to the tug, whose other root it pairs with).
    let mut shares: Vec<(f64, usize, usize)> = Vec::new();
    for (r, t) in tagged.iter().enumerate() {
        for (k, e) in t.1.iter().enumerate() {
            shares.push((*e, r, k));
        }
    }
    shares.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut owner: Vec<Option<(usize, f64)>> = vec![None; tagged.len()];
    let mut room = vec![2usize; dofs.len()];
    for &(e, r, k) in &shares {
        let need = if tagged[r].0.im > 0.0 { 2 } else { 1 };
        if owner[r].is_none() && room[k] >= need {
            owner[r] = Some((k, e));
            room[k] -= need;
        }
    }
    let mut out = Vec::new();
    for (k, dof) in dofs.iter().enumerate() {
        let roots: Vec<(f64, Complex<f64>)> = tagged
            .iter()
            .enumerate()
            .filter_map(|(r, t)| {
                // a root the capacities could not place stays with its best degree of freedom
                let (kk, e) = owner[r].unwrap_or(t.2);
                (kk == k).then_some((e, t.0))
            })
            .collect();
        if roots.is_empty() {
            continue;
        }
        let share = roots.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let lams: Vec<Complex<f64>> = roots.iter().map(|r| r.1).collect();
        let growth = lams.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
        let (wn, wd, zeta) = match lams.as_slice() {
            [l] if l.im > 0.0 => (l.norm(), l.im, -l.re / l.norm()),
            [l1, l2] if l1.im == 0.0 && l2.im == 0.0 && l1.re * l2.re > 0.0 => {
                let wn = (l1.re * l2.re).sqrt();
                (wn, 0.0, -(l1.re + l2.re) / (2.0 * wn))
            }
            _ => {
                // a real pair of opposite signs (a divergence) or another grouping: report
                // the fastest root
                let l = lams
                    .iter()
                    .max_by(|a, b| a.re.total_cmp(&b.re))
                    .copied()
                    .unwrap_or_default();
                (
                    l.norm(),
                    l.im.abs(),
                    if l.norm() > 0.0 {
                        -l.re / l.norm()
                    } else {
                        0.0
                    },
                )
            }
        };
        out.push((
            Mode {
                name: dof.name.clone(),
                energy_share: share,
                eigenvalues: lams.iter().map(|l| [l.re, l.im]).collect(),
                natural_frequency_rad_s: wn,
                damped_frequency_rad_s: wd,
                period_s: (wd > 0.0).then(|| std::f64::consts::TAU / wd),
                damping_ratio: zeta,
                growth_rate_1_s: growth,
                stable: growth < NEUTRAL_GROWTH_1_S,
            },
            dof.tether_acts,
        ));
    }
    out.sort_by(|a, b| {
        a.0.natural_frequency_rad_s
            .total_cmp(&b.0.natural_frequency_rad_s)
    });
    out
}

/// The equilibrium scenario: the scenario's parameters, every rate zero, both bodies at
/// the nominal towing attitude (the debris turned 180° about `z_B2` for the far side),
/// the tether at the static stretch of `T_n`.
fn equilibrium_scenario(scenario: &Scenario, side: AnchorSide) -> Result<Scenario, AnalysisError> {
    let mut f = scenario.file.clone();
    f.tug.initial_rate_deg_s = [0.0; 3];
    f.tug.initial_tilt_deg = [0.0; 3];
    f.debris.initial_rate_deg_s = [0.0; 3];
    f.debris.initial_tilt_deg = match side {
        AnchorSide::TugSide => [0.0; 3],
        AnchorSide::FarSide => [180.0, 0.0, 0.0],
    };
    f.initial.system_rate_deg_s = [0.0; 3];
    f.tether.initial_slack_m = 0.0;
    f.tug.thrust.schedule.clear();
    Scenario::from_file(f).map_err(|e| AnalysisError::Scenario(e.to_string()))
}

/// Find the equilibrium of one configuration, linearise about it, and list its modes.
pub fn analyze_configuration(
    scenario: &Scenario,
    side: AnchorSide,
) -> Result<Configuration, AnalysisError> {
    let eq = equilibrium_scenario(scenario, side)?;
    let y0 = eq.initial_state();
    let mut model = Model::new(eq.model_params());
    model.sync_modes(&y0);
    if !model.discrete.tether_taut {
        return Err(AnalysisError::Slack {
            thrust_n: scenario.file.tug.thrust.thrust_n,
        });
    }
    let lin = Linearisation::new(model, y0);
    // Newton refinement of the nominal geometry (the gravity gradient and the products of
    // inertia move the equilibrium by ~10⁻⁶ rad); the pseudo-inverse leaves the
    // near-neutral roll about the tether alone
    let mut x = lin.relative(&y0);
    let mut fx = lin.f(&x);
    for _ in 0..3 {
        let a = lin.jacobian(&x);
        let Ok(step) = a.svd(true, true).solve(&fx, 1e-6) else {
            break;
        };
        let x_new = x - step;
        let f_new = lin.f(&x_new);
        if f_new.norm() >= fx.norm() {
            break;
        }
        x = x_new;
        fx = f_new;
    }
    let a = lin.jacobian(&x);
    let tagged = modes(&lin, &a);
    let y_eq = lin.embed(&x);
    let k = lin.model.kinematics(&y_eq);
    let max_growth = tagged
        .iter()
        .map(|m| m.0.growth_rate_1_s)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Configuration {
        anchor_side: side,
        stable: tagged.iter().all(|m| m.0.stable),
        tether_modes_stable: tagged.iter().filter(|m| m.1).all(|m| m.0.stable),
        max_growth_rate_1_s: max_growth,
        tension_n: k.tension_n,
        span_m: k.rho_m,
        residual: fx.norm(),
        modes: tagged.into_iter().map(|m| m.0).collect(),
    })
}

/// Analyse both configurations of a scenario.
pub fn analyze(scenario: &Scenario) -> Result<Analysis, AnalysisError> {
    let f = &scenario.file;
    let p = scenario.model_params();
    let (m1, m2) = (f.tug.mass_kg, f.debris.mass_kg);
    let t_n = scenario.nominal_tension_n();
    let y0 = scenario.initial_state();
    let n = crate::reduced::system_frame(&p, &y0).omega_on_n.norm();
    let configurations = vec![
        analyze_configuration(scenario, AnchorSide::TugSide)?,
        analyze_configuration(scenario, AnchorSide::FarSide)?,
    ];
    let eig = SymmetricEigen::new(p.debris.inertia_kg_m2);
    let a2 = p.anchor_b2_m.norm();
    let a1 = p.tug_anchor_b1_m.norm();
    let span = configurations
        .first()
        .map_or(f.tether.length_m, |c| c.span_m);
    // the two principal axes farthest from the anchor direction (the tow line)
    let a_dir = p.anchor_b2_m.normalize();
    let mut axes: Vec<(f64, f64)> = (0..3)
        .map(|k| {
            (
                eig.eigenvectors.column(k).dot(&a_dir).abs(),
                eig.eigenvalues[k],
            )
        })
        .collect();
    axes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut perp: Vec<f64> = axes.iter().take(2).map(|a| a.1).collect();
    perp.sort_by(|a, b| b.total_cmp(a));
    let rho = span + a1 + a2;
    let swing = f.tug.thrust.thrust_n / (m1 * rho);
    let kp = f.tug.adcs.kp_n_m;
    let turn = if f.tug.adcs.enabled {
        kp / (kp + t_n * a1)
    } else {
        0.0
    };
    // debris inertia in O at the nominal attitude (x_B2 = −y_O, y_B2 = x_O, z_B2 = z_O)
    let j = &p.debris.inertia_kg_m2;
    let (j_rad, j_tow, j_norm) = (j[(1, 1)], j[(0, 0)], j[(2, 2)]);
    Ok(Analysis {
        scenario: scenario.name().to_string(),
        nominal_tension_n: t_n,
        thrust_n: f.tug.thrust.thrust_n,
        mean_motion_rad_s: n,
        configurations,
        estimates: Estimates {
            pendulum_rad_s: perp.iter().map(|jk| (t_n * a2 / jk).sqrt()).collect(),
            pendulum_finite_span_rad_s: perp
                .iter()
                .map(|jk| (t_n * a2 * (1.0 + a2 / span) / jk).sqrt())
                .collect(),
            axial_rad_s: (f.tether.ea_n / (f.tether.length_m * m1 * m2 / (m1 + m2))).sqrt(),
            swing_in_plane_rad_s: (swing - 3.0 * n * n).max(0.0).sqrt(),
            swing_out_of_plane_rad_s: (swing + n * n).sqrt(),
            swing_rigid_rad_s: (f.tug.thrust.thrust_n / (m1 * (span + a2)) * turn).sqrt(),
            debris_roll_growth_1_s: n * (4.0 * (j_rad - j_norm) / j_tow).max(0.0).sqrt(),
            tug_roll_rad_s: (kp / f.tug.inertia_kg_m2[0][0]).sqrt(),
        },
    })
}
/// A plain-text table of an analysis.
pub fn report(a: &Analysis) -> String {
    let mut s = format!(
        "{}: towing equilibrium at T_n = {:.3} N (thrust {} N), n = {:.4e} rad/s\n",
        a.scenario, a.nominal_tension_n, a.thrust_n, a.mean_motion_rad_s
    );
    for c in &a.configurations {
        let side = match c.anchor_side {
            AnchorSide::TugSide => "anchor on the tug side",
            AnchorSide::FarSide => "anchor on the far side",
        };
        let verdict = if c.stable {
            "STABLE"
        } else if c.tether_modes_stable {
            "tether modes STABLE (gravity-gradient roll about the tow line unstable)"
        } else {
            "UNSTABLE"
        };
        s += &format!(
            "\n{side}: {verdict}; tension {:.3} N, span {:.4} m, max growth rate {:.3e} 1/s\n",
            c.tension_n, c.span_m, c.max_growth_rate_1_s
        );
        s += &format!(
            "  {:<92} {:>11} {:>10} {:>8} {:>11}\n",
            "mode", "ω_n [rad/s]", "period [s]", "ζ [-]", "growth[1/s]"
        );
        for m in &c.modes {
            s += &format!(
                "  {:<92} {:>11.5} {:>10} {:>8.4} {:>11.3e}\n",
                m.name,
                m.natural_frequency_rad_s,
                m.period_s.map_or("-".into(), |p| format!("{p:.2}")),
                m.damping_ratio,
                m.growth_rate_1_s
            );
        }
    }
    let e = &a.estimates;
    s += &format!(
        "\nclosed-form estimates (docs/analysis.md):\n  pendulum √(T|a2|/J) {:.5?} rad/s, with the finite span {:.5?} rad/s\n  axial √(EA/(l m*)) {:.5} rad/s\n  swing: dumbbell {:.5} / {:.5} rad/s, with the rigid bodies and the ADCS {:.5} rad/s\n  tug roll √(kp/J) {:.5} rad/s; debris gravity-gradient roll growth {:.3e} 1/s\n",
        e.pendulum_rad_s,
        e.pendulum_finite_span_rad_s,
        e.axial_rad_s,
        e.swing_in_plane_rad_s,
        e.swing_out_of_plane_rad_s,
        e.swing_rigid_rad_s,
        e.tug_roll_rad_s,
        e.debris_roll_growth_1_s
    );
    s
}

/// Arguments of `tst-sim analyze`.
#[derive(Debug, Clone, clap::Args)]
pub struct AnalyzeArgs {
    /// scenario file (TOML)
    pub scenario: PathBuf,
    /// output folder for analysis.json [default: out/<scenario name>/]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// print the JSON instead of the table
    #[arg(long)]
    pub json: bool,
}

/// `tst-sim analyze`: analyse, print, write `analysis.json`.
pub fn run_cli(args: &AnalyzeArgs) -> Result<(), String> {
    let scenario = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let a = analyze(&scenario).map_err(|e| e.to_string())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(scenario.name()));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&a).map_err(|e| e.to_string())?;
    let path = out.join("analysis.json");
    std::fs::write(&path, json.clone() + "\n")
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    if args.json {
        crate::outln!("{json}");
    } else {
        crate::out!("{}", report(&a));
        crate::outln!("wrote {}", path.display());
    }
    Ok(())
}
