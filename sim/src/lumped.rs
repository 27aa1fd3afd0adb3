//! The lumped-mass (bead) tether (issue 21): the full model's ([`crate::model`]) two rigid
//! bodies joined by
//! `N` point masses and `N + 1` axial Kelvin–Voigt segments that act only in tension.
//!
//! State (`D = 32 + 6 N` components): the full model's 32 ([`idx`]), then for each bead
//! `k = 1..N`, from the tug toward the debris, its position and velocity in `N`
//! ([`bead_index`]). Node 0 is the tug's attachment point `P1`, node `N + 1` the debris's
//! `P2`; segment `j` joins node `j` to node `j + 1`.
//!
//! - Bead mass `m_b = ρ_lin l0 / (N + 1)`; the two half beads at the ends go to the tug's
//!   and the debris's translational mass.
//! - Segment `j`: `d_j = x_j − x_{j+1}`, `ρ_j = |d_j|`, `e_j = d_j/ρ_j`,
//!   `ρ̇_j = e_j·(ẋ_j − ẋ_{j+1})`, unstretched length `l_s = l/(N + 1)`, force
//!   `F_j = EA (ρ_j − l_s)/l_s + C (ρ̇_j l_s − ρ_j l̇_s)/l_s²` (the massless law per
//!   segment: EA and C are per unit strain), tension `T_j = max(0, F_j)` while the segment
//!   is taut, zero when slack; node `j` feels `−T_j e_j`, node `j + 1` feels `+T_j e_j`.
//! - The reel rescales every segment (`l_s = l/(N + 1)`, the bead masses fixed): the drum
//!   stays smooth (no node is created or destroyed mid-step), momentum is exact, and the
//!   mass the reel would move in or out (`ρ_lin |Δl|`, grams here) is ignored (docs/model.md).
//! - Gravity (with J2 when on) acts on every bead: the gravity gradient across the tether
//!   follows from the beads' own positions.
//! - Each segment's slack ↔ taut switch is a mode, like the massless tether's, with the
//!   event functions `ρ_j − l_s` and `F_j`; both integrators locate them.

use nalgebra::{SVector, UnitQuaternion, Vector3};

use crate::integrate::OdeSystem;
use crate::model::{
    idx, normalize_quaternions, BodyLoads, EventKind, EventRecord, Model, State, StateVec, N_STATE,
};

/// Largest number of beads any lumped tether may have (the segment modes are a bit mask).
pub const MAX_BEADS: usize = 62;

/// [-] index in the lumped state of bead `k`'s position (`k = 1..=N`); its velocity
/// follows at `+3`.
pub const fn bead_index(k: usize) -> usize {
    N_STATE + 6 * (k - 1)
}

/// The tether's shape and end loads at one instant: what a lumped tether adds to the
/// full model's measures (a massless tether has none: its two ends see one force).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetherShape {
    /// [N] tension of the segment at the tug (what the load cell reads)
    pub tension_tug_n: f64,
    /// [-] unit vector of the segment at the tug, from its far node toward `P1`, in `N`
    pub e_tug_n: Vector3<f64>,
    /// [N] tension of the segment at the debris
    pub tension_debris_n: f64,
    /// [-] unit vector of the segment at the debris, from `P2` toward its far node, in `N`
    pub e_debris_n: Vector3<f64>,
    /// [N] the largest segment tension
    pub max_tension_n: f64,
    /// [N] the smallest segment tension
    pub min_tension_n: f64,
    /// number of beads
    pub beads: usize,
    /// [m] bead positions in `N`, tug to debris (first `beads` entries)
    pub beads_n_m: [Vector3<f64>; MAX_BEADS],
}

/// The lumped tether's own parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LumpedParams {
    /// [kg/m] linear density ρ_lin
    pub linear_density_kg_m: f64,
    /// [kg] mass of one bead `ρ_lin l0 / (N + 1)`
    pub bead_mass_kg: f64,
}

/// The full model with a lumped tether of `(D − 32)/6` beads and `E = 2 (N + 1) + 3`
/// event functions: `ρ_j − l_s` per segment, `F_j` per segment, the two winch stops,
/// and the break load against the largest segment tension.
#[derive(Debug, Clone)]
pub struct LumpedModel<const D: usize, const E: usize> {
    /// the full model: bodies (the half end beads in their masses), winch, offsets,
    /// thrust, ADCS, discrete state and commands
    pub model: Model,
    /// the tether's own parameters
    pub lumped: LumpedParams,
    /// [-] bit `j`: segment `j` transmits force (kept as a mode, switched at events)
    taut: u64,
}

/// Geometry and forces of every segment at one state. The arrays have `E` entries, the
/// model's event count `2 N + 5`: at least the `N + 2` nodes, and a length the compiler
/// knows from the model's type (`N + 2` itself is not a type-level constant in stable
/// Rust). Sized for `MAX_BEADS` they cost more than the physics on a short chain: the
/// right-hand side zeroed and moved ≈ 6 KB per call (docs/performance.md).
struct Segments<const E: usize> {
    /// [m] node positions in `N` (0 = `P1`, `N + 1` = `P2`)
    x: [Vector3<f64>; E],
    /// [-] unit vectors `e_j` in `N`
    e: [Vector3<f64>; E],
    /// [m] spans `ρ_j`
    rho: [f64; E],
    /// [N] unclipped Kelvin–Voigt forces `F_j`
    kv: [f64; E],
    /// [N] transmitted tensions `T_j`
    t: [f64; E],
}

impl<const D: usize, const E: usize> LumpedModel<D, E> {
    /// Number of beads.
    pub const BEADS: usize = (D - N_STATE) / 6;
    /// Number of segments.
    pub const SEGMENTS: usize = Self::BEADS + 1;

    /// The full model `model` with a lumped tether of density `linear_density_kg_m` and
    /// unstretched length `l0_m`; the two half end beads are added to the bodies' masses.
    /// `None` when `D`, `E` do not describe 1 to [`MAX_BEADS`] beads.
    pub fn new(mut model: Model, linear_density_kg_m: f64, l0_m: f64) -> Option<Self> {
        let beads = (D.checked_sub(N_STATE)?) / 6;
        if beads == 0 || beads > MAX_BEADS || N_STATE + 6 * beads != D || E != 2 * beads + 5 {
            return None;
        }
        let bead_mass_kg = linear_density_kg_m * l0_m / (beads + 1) as f64;
        model.params.tug.mass_kg += 0.5 * bead_mass_kg;
        model.params.debris.mass_kg += 0.5 * bead_mass_kg;
        Some(Self {
            model,
            lumped: LumpedParams {
                linear_density_kg_m,
                bead_mass_kg,
            },
            taut: 0,
        })
    }

    /// The full model's 32-component state out of a lumped state.
    pub fn bodies_state(y: &SVector<f64, D>) -> StateVec {
        y.fixed_rows::<N_STATE>(0).into_owned()
    }

    /// A lumped state from the full model's state `y32`: the beads evenly spaced on the
    /// straight line `P1 → P2`, their velocities interpolated between the anchors' (the
    /// exact velocity of a line moving rigidly).
    pub fn state_from_full(&self, y32: &StateVec) -> SVector<f64, D> {
        let s = State::view(y32);
        let (big_p1, v_p1, big_p2, v_p2) = self.anchors(&s);
        let mut y = SVector::<f64, D>::zeros();
        y.fixed_rows_mut::<N_STATE>(0).copy_from(y32);
        let n = Self::SEGMENTS as f64;
        for k in 1..=Self::BEADS {
            let f = k as f64 / n;
            let i = bead_index(k);
            y.fixed_rows_mut::<3>(i)
                .copy_from(&(big_p1 + (big_p2 - big_p1) * f));
            y.fixed_rows_mut::<3>(i + 3)
                .copy_from(&(v_p1 + (v_p2 - v_p1) * f));
        }
        y
    }

    /// [m], [m/s] the attachment points `P1`, `Ṗ1`, `P2`, `Ṗ2` in `N`.
    fn anchors(&self, s: &State) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let q_nb1 = UnitQuaternion::from_quaternion(s.q1);
        let q_nb2 = UnitQuaternion::from_quaternion(s.q2);
        let rates = self.model.offset_rates(s);
        let k = self.model.kinematics_of(s, &q_nb1, &q_nb2, rates);
        let (p1_dot_b1, p2_dot_b2) = self.anchor_rates_b(rates);
        let v_p1 = s.v1 + k.r_nb1 * (s.w1.cross(&k.p1_b1_m) + p1_dot_b1);
        let v_p2 = s.v2 + k.r_nb2 * (s.w2.cross(&k.p2_b2_m) + p2_dot_b2);
        (
            s.r1 + k.r_nb1 * k.p1_b1_m,
            v_p1,
            s.r2 + k.r_nb2 * k.p2_b2_m,
            v_p2,
        )
    }

    /// [m/s] the anchors' motion in their body frames, `ṗ1 = M1 δ̇1`, `ṗ2 = M2 δ̇`.
    fn anchor_rates_b(
        &self,
        (offset_rate, tug_offset_rate): ([f64; 2], [f64; 2]),
    ) -> (Vector3<f64>, Vector3<f64>) {
        let p = &self.model.params;
        (
            p.tug_offset_axes_b1[0] * tug_offset_rate[0]
                + p.tug_offset_axes_b1[1] * tug_offset_rate[1],
            p.offset_axes_b2[0] * offset_rate[0] + p.offset_axes_b2[1] * offset_rate[1],
        )
    }

    /// Every segment's geometry, Kelvin–Voigt force and tension (the latter through the
    /// modes; `all_taut` ignores them, for [`LumpedModel::sync_modes`]), from the node
    /// positions and velocities.
    fn segments(
        &self,
        y: &SVector<f64, D>,
        anchors: (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>),
        all_taut: bool,
    ) -> Segments<E> {
        let (big_p1, v_p1, big_p2, v_p2) = anchors;
        let tp = &self.model.params.tether;
        let n = Self::SEGMENTS as f64;
        let l_s = y[idx::LEN] / n;
        let l_s_dot = y[idx::LEN_RATE] / n;
        let broken = self.model.discrete.tether_broken;
        let mut seg = Segments {
            x: [Vector3::zeros(); E],
            e: [Vector3::zeros(); E],
            rho: [0.0; E],
            kv: [0.0; E],
            t: [0.0; E],
        };
        let mut u = [Vector3::zeros(); E];
        seg.x[0] = big_p1;
        u[0] = v_p1;
        let nodes = seg.x[1..=Self::BEADS]
            .iter_mut()
            .zip(&mut u[1..=Self::BEADS]);
        for (k, (x, v)) in nodes.enumerate() {
            let i = bead_index(k + 1);
            *x = Vector3::new(y[i], y[i + 1], y[i + 2]);
            *v = Vector3::new(y[i + 3], y[i + 4], y[i + 5]);
        }
        seg.x[Self::SEGMENTS] = big_p2;
        u[Self::SEGMENTS] = v_p2;
        for j in 0..Self::SEGMENTS {
            let d = seg.x[j] - seg.x[j + 1];
            let rho = d.norm();
            let e = if rho > 0.0 { d / rho } else { Vector3::x() };
            let rho_dot = e.dot(&(u[j] - u[j + 1]));
            let kv = tp.ea_n * (rho - l_s) / l_s
                + tp.damping_n_s * (rho_dot * l_s - rho * l_s_dot) / (l_s * l_s);
            let taut = all_taut || (self.taut >> j) & 1 == 1;
            seg.e[j] = e;
            seg.rho[j] = rho;
            seg.kv[j] = kv;
            seg.t[j] = if taut && !broken { kv.max(0.0) } else { 0.0 };
        }
        seg
    }

    /// Set every segment's mode from the state: taut when it is longer than `l_s` and
    /// its Kelvin–Voigt force pulls.
    pub fn sync_modes(&mut self, y: &SVector<f64, D>) {
        let s = State::view(&Self::bodies_state(y));
        let seg = self.segments(y, self.anchors(&s), true);
        let l_s = y[idx::LEN] / Self::SEGMENTS as f64;
        self.taut = 0;
        if self.model.discrete.tether_broken {
            return;
        }
        for j in 0..Self::SEGMENTS {
            if seg.rho[j] > l_s && seg.kv[j] > 0.0 {
                self.taut |= 1 << j;
            }
        }
        // the full model's own flag: taut while the tug-end segment pulls
        self.model.discrete.tether_taut = self.taut & 1 == 1;
    }

    /// The tether's shape and end loads at state `y`.
    pub fn shape(&self, y: &SVector<f64, D>) -> TetherShape {
        let s = State::view(&Self::bodies_state(y));
        let seg = self.segments(y, self.anchors(&s), false);
        let last = Self::SEGMENTS - 1;
        let mut beads_n_m = [Vector3::zeros(); MAX_BEADS];
        beads_n_m[..Self::BEADS].copy_from_slice(&seg.x[1..=Self::BEADS]);
        let tensions = &seg.t[..Self::SEGMENTS];
        TetherShape {
            tension_tug_n: seg.t[0],
            e_tug_n: seg.e[0],
            tension_debris_n: seg.t[last],
            e_debris_n: seg.e[last],
            max_tension_n: tensions.iter().copied().fold(0.0, f64::max),
            min_tension_n: tensions.iter().copied().fold(f64::INFINITY, f64::min),
            beads: Self::BEADS,
            beads_n_m,
        }
    }

    /// [J] total energy in free space (`μ = 0`: no potential but the strain): both bodies'
    /// translational and rotational kinetic energy, the beads' kinetic energy and every
    /// taut segment's strain energy `EA (ρ_j − l_s)²/(2 l_s)`. With gravity on, the
    /// gravitational potential of bodies and beads is added.
    pub fn energy_j(&self, y: &SVector<f64, D>) -> f64 {
        let p = &self.model.params;
        let s = State::view(&Self::bodies_state(y));
        let mut e = 0.5 * p.tug.mass_kg * s.v1.norm_squared()
            + 0.5 * p.debris.mass_kg * s.v2.norm_squared()
            + 0.5 * s.w1.dot(&(p.tug.inertia_kg_m2 * s.w1))
            + 0.5 * s.w2.dot(&(p.debris.inertia_kg_m2 * s.w2));
        e += p.tug.mass_kg * p.gravity.potential(&s.r1)
            + p.debris.mass_kg * p.gravity.potential(&s.r2);
        let m_b = self.lumped.bead_mass_kg;
        for k in 1..=Self::BEADS {
            let i = bead_index(k);
            let r = Vector3::new(y[i], y[i + 1], y[i + 2]);
            let v = Vector3::new(y[i + 3], y[i + 4], y[i + 5]);
            e += 0.5 * m_b * v.norm_squared() + m_b * p.gravity.potential(&r);
        }
        let seg = self.segments(y, self.anchors(&s), true);
        let l_s = y[idx::LEN] / Self::SEGMENTS as f64;
        for j in 0..Self::SEGMENTS {
            let stretch = seg.rho[j] - l_s;
            if stretch > 0.0 {
                e += p.tether.ea_n * stretch * stretch / (2.0 * l_s);
            }
        }
        e
    }
}

impl<const D: usize, const E: usize> OdeSystem<D, E> for LumpedModel<D, E> {
    fn begin(&mut self, _t: f64, y: &SVector<f64, D>) {
        self.sync_modes(y);
    }

    fn rhs(&self, t: f64, y: &SVector<f64, D>) -> SVector<f64, D> {
        let y32 = Self::bodies_state(y);
        let s = State::view(&y32);
        let q_nb1 = UnitQuaternion::from_quaternion(s.q1);
        let q_nb2 = UnitQuaternion::from_quaternion(s.q2);
        let rates = self.model.offset_rates(&s);
        let k = self.model.kinematics_of(&s, &q_nb1, &q_nb2, rates);
        let (p1_dot_b1, p2_dot_b2) = self.anchor_rates_b(rates);
        let anchors = (
            s.r1 + k.r_nb1 * k.p1_b1_m,
            s.v1 + k.r_nb1 * (s.w1.cross(&k.p1_b1_m) + p1_dot_b1),
            s.r2 + k.r_nb2 * k.p2_b2_m,
            s.v2 + k.r_nb2 * (s.w2.cross(&k.p2_b2_m) + p2_dot_b2),
        );
        let seg = self.segments(y, anchors, false);
        let last = Self::SEGMENTS - 1;
        let d32 = self.model.bodies_rhs(
            t,
            &s,
            &q_nb1,
            &BodyLoads {
                r_nb1: &k.r_nb1,
                r_nb2: &k.r_nb2,
                p1_b1_m: &k.p1_b1_m,
                p2_b2_m: &k.p2_b2_m,
                f1_n: -seg.e[0] * seg.t[0],
                f2_n: seg.e[last] * seg.t[last],
            },
            rates,
        );
        let mut d = SVector::<f64, D>::zeros();
        d.fixed_rows_mut::<N_STATE>(0).copy_from(&d32);
        let inv_m = 1.0 / self.lumped.bead_mass_kg;
        let gravity = &self.model.params.gravity;
        for kb in 1..=Self::BEADS {
            let i = bead_index(kb);
            // bead kb is node kb: pulled by segment kb − 1 (toward the tug) and kb
            let f = seg.e[kb - 1] * seg.t[kb - 1] - seg.e[kb] * seg.t[kb];
            let a = gravity.acceleration(&seg.x[kb]) + f * inv_m;
            for c in 0..3 {
                d[i + c] = y[i + 3 + c];
                d[i + 3 + c] = a[c];
            }
        }
        d
    }

    fn events(&self, _t: f64, y: &SVector<f64, D>) -> [f64; E] {
        let w = &self.model.params.winch;
        let discrete = &self.model.discrete;
        let mut g = [1.0; E];
        let nseg = Self::SEGMENTS;
        g[2 * nseg] = if discrete.at_min_stop {
            1.0
        } else {
            y[idx::LEN] - w.min_length_m
        };
        g[2 * nseg + 1] = if discrete.at_max_stop {
            1.0
        } else {
            w.max_length_m - y[idx::LEN]
        };
        if discrete.tether_broken {
            return g;
        }
        let s = State::view(&Self::bodies_state(y));
        let seg = self.segments(y, self.anchors(&s), false);
        let l_s = y[idx::LEN] / nseg as f64;
        let mut t_max: f64 = 0.0;
        for j in 0..nseg {
            g[j] = seg.rho[j] - l_s;
            g[nseg + j] = seg.kv[j];
            t_max = t_max.max(seg.t[j]);
        }
        g[2 * nseg + 2] = self.model.params.tether.break_n - t_max;
        g
    }

    fn on_event(&mut self, index: usize, t: f64, rising: bool, y: &mut SVector<f64, D>) {
        let nseg = Self::SEGMENTS;
        let kind = match index {
            i if i < nseg => EventKind::TautSlack,
            i if i < 2 * nseg => EventKind::ForceZero,
            i if i == 2 * nseg => EventKind::WinchMinStop,
            i if i == 2 * nseg + 1 => EventKind::WinchMaxStop,
            _ => EventKind::Break,
        };
        self.model.event_count += 1;
        self.model.last_event = Some(EventRecord {
            kind,
            t_s: t,
            rising,
        });
        let (mut len, mut len_rate) = (y[idx::LEN], y[idx::LEN_RATE]);
        let resync = self.model.discrete.apply_event(
            kind,
            rising,
            &self.model.params.winch,
            &mut len,
            &mut len_rate,
        );
        y[idx::LEN] = len;
        y[idx::LEN_RATE] = len_rate;
        if resync || kind == EventKind::Break {
            self.sync_modes(y);
        }
    }
}

/// Renormalise both quaternions of a lumped state in place.
pub fn normalize_lumped_quaternions<const D: usize>(y: &mut SVector<f64, D>) {
    let mut y32: StateVec = y.fixed_rows::<N_STATE>(0).into_owned();
    normalize_quaternions(&mut y32);
    y.fixed_rows_mut::<N_STATE>(0).copy_from(&y32);
}
