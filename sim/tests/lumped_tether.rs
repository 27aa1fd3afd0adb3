//! The lumped-mass tether against theory (issue 21): the axial wave's arrival after
//! `L/c`, the free–fixed chain's modes, the massless limit of the scenario of record, and
//! the energy of a conservative run. Every expected value is written out from the theory
//! (or computed here from the state), never taken from the code under test.

use nalgebra::{SVector, Vector3};
use tst_sim::flight::Policy;
use tst_sim::integrate::{AdaptiveConfig, DormandPrince, Integrator, Rk4};
use tst_sim::lumped::{bead_index, LumpedModel};
use tst_sim::model::{idx, Commands, Model, State};
use tst_sim::scenario::{Scenario, TetherModel};
use tst_sim::sim::{RunOptions, Simulation};

/// A two-body scenario in free space with nothing but the tether acting: no gravity
/// gradient, no ADCS, no thrust, no damping; the debris `debris_kg` heavy.
fn bare(tug_kg: f64, debris_kg: f64) -> Scenario {
    let mut s = tst_testkit::load("free_space.toml");
    let f = &mut s.file;
    f.tug.mass_kg = tug_kg;
    f.tug.initial_tilt_deg = [0.0; 3];
    f.tug.initial_rate_deg_s = [0.0; 3];
    f.debris.mass_kg = debris_kg;
    f.debris.inertia_kg_m2 = [
        [debris_kg, 0.0, 0.0],
        [0.0, debris_kg, 0.0],
        [0.0, 0.0, debris_kg],
    ];
    f.debris.initial_tilt_deg = [0.0; 3];
    f.debris.initial_rate_deg_s = [0.0; 3];
    f.tether.damping_n_s = 0.0;
    f.tug.thrust.thrust_n = 0.0;
    f.tug.adcs.enabled = false;
    f.initial.system_rate_deg_s = [0.0; 3];
    s
}

/// [m] unit vector from the debris toward the tug along the initial tether line.
fn line(y: &SVector<f64, 32>) -> Vector3<f64> {
    let s = State::view(y);
    (s.r1 - s.r2).normalize()
}

/// Axial wave (c = √(EA/ρ_lin)): both ends on bodies of 10⁹ kg, the tether straight at its
/// unstretched length and at rest, then the tug end moves away at a constant 0.1 m/s: the
/// tension step this launches reaches the debris end after L/c. Arrival = the debris-end
/// tension crossing the launched step's amplitude `v √(EA ρ_lin)` (half of the doubled
/// tension a fixed end reflects), located within one segment's transit time `l_s/c` (the
/// chain's own time step: a chain of beads carries no sharper front).
#[test]
fn an_axial_tension_step_reaches_the_far_end_after_l_over_c() {
    const N: usize = 24;
    let heavy = 1e9;
    let s = bare(heavy, heavy);
    let mut params = s.model_params();
    params.tug.inertia_kg_m2 *= 1e9 / 300.0;
    params.tug.inertia_inv /= 1e9 / 300.0;
    let (ea, rho, l0) = (s.file.tether.ea_n, 0.05, s.file.tether.length_m);
    let mut m = LumpedModel::<{ 32 + 6 * N }, { 2 * N + 5 }>::new(Model::new(params), rho, l0)
        .expect("24 beads");
    m.model.set_commands(Commands::default());
    let y32 = s.initial_state();
    let e = line(&y32);
    let mut y = m.state_from_full(&y32);
    let v = 0.1;
    for c in 0..3 {
        y[idx::V1 + c] += v * e[c];
    }
    let c_wave = (ea / rho).sqrt();
    let t_arrival = l0 / c_wave;
    let t_seg = l0 / (N as f64 + 1.0) / c_wave;
    let step_n = v * (ea * rho).sqrt();
    let mut integ = Integrator::Rk4(Rk4 { max_step_s: 1e-5 });
    let (dt, mut t) = (2e-5, 0.0);
    let mut prev = (0.0, 0.0);
    let mut crossed = None;
    while t < 3.0 * t_arrival && crossed.is_none() {
        integ
            .advance(&mut m, t, &mut y, t + dt)
            .expect("integration");
        t += dt;
        let far = m.shape(&y).tension_debris_n;
        if prev.1 < step_n && far >= step_n {
            // linear interpolation between the two samples
            crossed = Some(prev.0 + (t - prev.0) * (step_n - prev.1) / (far - prev.1));
        }
        prev = (t, far);
    }
    let t_cross = crossed.expect("the step never reached the far end");
    println!(
        "axial wave: arrival {:.4} ms, L/c = {:.4} ms (c = {:.1} m/s), difference {:.4} ms, one segment's transit {:.4} ms",
        t_cross * 1e3,
        t_arrival * 1e3,
        c_wave,
        (t_cross - t_arrival) * 1e3,
        t_seg * 1e3
    );
    assert!(
        (t_cross - t_arrival).abs() <= t_seg,
        "arrival {t_cross} s vs L/c = {t_arrival} s (tolerance {t_seg} s)"
    );
}

/// |X(ω)| of the Hann-windowed record `x` sampled every `dt`.
fn spectrum_at(x: &[f64], dt: f64, w: f64) -> f64 {
    let n = x.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (i, xi) in x.iter().enumerate() {
        let hann = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n).cos();
        let ph = w * i as f64 * dt;
        re += hann * xi * ph.cos();
        im -= hann * xi * ph.sin();
    }
    (re * re + im * im).sqrt()
}

/// Free–fixed chain: the debris 10¹² kg (fixed), the tug as heavy as one bead (its half
/// bead included) and free, 20 N of thrust keeping every segment taut; N equal masses and
/// N springs `k = EA/l_s`. The first three axial frequencies of a short free run's
/// spectrum (the tug's position along the line, Hann window, peaks refined by golden
/// section) match `ω_j = 2√(k/m) sin((2j−1)π/(2(2N+1)))` within 0.1 %.
#[test]
fn free_fixed_chain_modes_match_the_analytic_frequencies() {
    const BEADS: usize = 4;
    let n_masses = BEADS + 1;
    let (rho, l0) = (0.1, 50.0);
    let m_b = rho * l0 / n_masses as f64;
    let mut s = bare(0.5 * m_b, 1e12);
    s.file.tug.thrust.thrust_n = 20.0;
    let ea = s.file.tether.ea_n;
    let mut m = LumpedModel::<{ 32 + 6 * BEADS }, { 2 * BEADS + 5 }>::new(
        Model::new(s.model_params()),
        rho,
        l0,
    )
    .expect("4 beads");
    m.model.set_commands(Commands::default());
    let y32 = s.initial_state();
    let e = line(&y32);
    let mut y = m.state_from_full(&y32);
    for c in 0..3 {
        y[idx::V1 + c] += 0.01 * e[c];
    }
    let mut integ = Integrator::Rk4(Rk4 { max_step_s: 5e-4 });
    let (dt, duration) = (1e-3, 60.0);
    let n = (duration / dt) as usize;
    let mut x = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        integ
            .advance(&mut m, t, &mut y, t + dt)
            .expect("integration");
        let sh = m.shape(&y);
        assert!(sh.min_tension_n > 0.0, "a segment went slack at {t} s");
        let s =
            State::view(&LumpedModel::<{ 32 + 6 * BEADS }, { 2 * BEADS + 5 }>::bodies_state(&y));
        x.push((s.r1 - s.r2).dot(&e));
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    for xi in &mut x {
        *xi -= mean;
    }
    // coarse scan 2..200 rad/s, local maxima, the three largest refined
    let grid: Vec<(f64, f64)> = (0..4000)
        .map(|i| {
            let w = 2.0 + i as f64 * 0.05;
            (w, spectrum_at(&x, dt, w))
        })
        .collect();
    let mut peaks: Vec<(f64, f64)> = grid
        .windows(3)
        .filter(|g| g[1].1 > g[0].1 && g[1].1 > g[2].1)
        .map(|g| g[1])
        .collect();
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut found: Vec<f64> = peaks
        .iter()
        .take(3)
        .map(|&(w0, _)| {
            let (mut a, mut b) = (w0 - 0.05, w0 + 0.05);
            let g = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..60 {
                let (c, d) = (b - g * (b - a), a + g * (b - a));
                if spectrum_at(&x, dt, c) > spectrum_at(&x, dt, d) {
                    b = d;
                } else {
                    a = c;
                }
            }
            0.5 * (a + b)
        })
        .collect();
    found.sort_by(f64::total_cmp);
    let k = ea / (l0 / n_masses as f64);
    let nn = n_masses as f64;
    for (j, w) in found.iter().enumerate() {
        let jj = (j + 1) as f64;
        let theory = 2.0
            * (k / m_b).sqrt()
            * ((2.0 * jj - 1.0) * std::f64::consts::PI / (2.0 * (2.0 * nn + 1.0))).sin();
        let rel = (w - theory) / theory;
        println!(
            "chain mode {}: {w:.5} rad/s, theory {theory:.5} rad/s, relative {rel:.2e}",
            j + 1
        );
        assert!(rel.abs() < 1e-3, "mode {}: {w} vs {theory}", j + 1);
    }
    assert_eq!(found.len(), 3);
}

/// Massless limit: the scenario of record, uncontrolled (length and offset held, so that
/// only the physics acts), on a lumped tether of one bead and 0.1 g/m (5 g in all against
/// 1800 kg of bodies) keeps the anchor angle of the massless tether within 0.01° at every
/// tick of the 900 s. (Closed by the controller, the comparison measures the closed loop's
/// sensitivity instead: the massless model against itself at a 0.2 ms instead of a 25 ms
/// step already differs by 0.1°, the load cell's 0.01 N quantum and the controller's `f32`
/// turning µ-level differences into other commands; docs/model.md.)
#[test]
fn a_nearly_massless_lumped_tether_swings_the_debris_like_the_massless_one() {
    let massless = tst_testkit::load("detumble.toml");
    let mut lumped = massless.clone();
    lumped.file.tether.model = TetherModel::Lumped;
    lumped.file.tether.nodes = Some(1);
    lumped.file.tether.linear_density_kg_m = Some(1e-4);
    // 24 µs: inside the stability limit of the damped 2.5 g bead (validation checks it)
    lumped.file.integrator.substeps = 4100;
    let lumped = Scenario::from_file(lumped.file).expect("valid lumped scenario");
    let opts = RunOptions {
        seed: 1,
        policy: Policy::Hold,
    };
    let a = Simulation::new(&massless, opts)
        .unwrap()
        .run(|_, _| {})
        .unwrap();
    let b = Simulation::new(&lumped, opts)
        .unwrap()
        .run(|_, _| {})
        .unwrap();
    assert!(b.summary.lumped_tether.is_some(), "the summary says lumped");
    assert_eq!(a.rows.len(), b.rows.len());
    let mut worst = (0.0f64, 0.0);
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        let d = (ra.anchor_angle_deg - rb.anchor_angle_deg).abs();
        if d > worst.0 {
            worst = (d, ra.t);
        }
    }
    let peak = a.summary.peak_anchor_angle_deg;
    println!(
        "massless limit: largest anchor-angle difference {:.3e} deg (at {:.1} s) over {} s, the anchor angle swinging up to {peak:.1} deg",
        worst.0, worst.1, massless.file.duration_s
    );
    assert!(peak > 10.0, "the uncontrolled debris must swing");
    assert!(
        worst.0 < 0.01,
        "anchor angle differs by {} deg at {} s",
        worst.0,
        worst.1
    );
}

/// [J] total energy of a lumped state in free space, written out here: the bodies'
/// translational and rotational kinetic energy, the beads' kinetic energy, and each taut
/// segment's strain energy `EA (ρ_j − l_s)²/(2 l_s)` from the node positions.
fn energy<const D: usize, const E: usize>(m: &LumpedModel<D, E>, y: &SVector<f64, D>) -> f64 {
    let p = &m.model.params;
    let beads = (D - 32) / 6;
    let y32: SVector<f64, 32> = y.fixed_rows::<32>(0).into_owned();
    let s = State::view(&y32);
    let mut e = 0.5 * p.tug.mass_kg * s.v1.norm_squared()
        + 0.5 * p.debris.mass_kg * s.v2.norm_squared()
        + 0.5 * s.w1.dot(&(p.tug.inertia_kg_m2 * s.w1))
        + 0.5 * s.w2.dot(&(p.debris.inertia_kg_m2 * s.w2));
    let k = m.model.kinematics(&y32);
    let mut nodes = vec![s.r1 + k.r_nb1 * k.p1_b1_m];
    for b in 1..=beads {
        let i = bead_index(b);
        nodes.push(Vector3::new(y[i], y[i + 1], y[i + 2]));
        e +=
            0.5 * m.lumped.bead_mass_kg * Vector3::new(y[i + 3], y[i + 4], y[i + 5]).norm_squared();
    }
    nodes.push(s.r2 + k.r_nb2 * k.p2_b2_m);
    let l_s = s.len / (beads + 1) as f64;
    for w in nodes.windows(2) {
        let stretch = (w[0] - w[1]).norm() - l_s;
        if stretch > 0.0 {
            e += p.tether.ea_n * stretch * stretch / (2.0 * l_s);
        }
    }
    e
}

/// Energy: the free-space scenario (tumbling bodies, no damping, no thrust, winch and
/// offset locked) on a lumped tether of 4 beads, adaptive at rtol = atol = 1e-12: total
/// energy constant to 1e-9 relative over 200 s.
#[test]
fn a_conservative_lumped_run_keeps_its_energy_to_1e_9() {
    const BEADS: usize = 4;
    let s = tst_testkit::load("free_space.toml");
    let mut m = LumpedModel::<{ 32 + 6 * BEADS }, { 2 * BEADS + 5 }>::new(
        Model::new(s.model_params()),
        0.05,
        s.file.tether.length_m,
    )
    .expect("4 beads");
    m.model.set_commands(Commands::default());
    let mut y = m.state_from_full(&s.initial_state());
    let e0 = energy(&m, &y);
    let mut integ = Integrator::Adaptive(DormandPrince::new(AdaptiveConfig {
        rtol: 1e-12,
        atol: 1e-12,
        max_step_s: 0.1,
        ..AdaptiveConfig::default()
    }));
    let (mut worst, mut t_min) = (0.0f64, f64::INFINITY);
    let mut events = 0;
    for k in 0..2000 {
        let (t0, t1) = (k as f64 * 0.1, (k + 1) as f64 * 0.1);
        events += integ
            .advance(&mut m, t0, &mut y, t1)
            .expect("integration")
            .events;
        worst = worst.max(((energy(&m, &y) - e0) / e0).abs());
        t_min = t_min.min(m.shape(&y).min_tension_n);
    }
    println!(
        "lumped energy: relative drift {worst:.3e} over 200 s (E0 = {e0:.4} J), smallest segment tension {t_min:.2} N, {events} slack/taut events"
    );
    assert!(worst < 1e-9, "energy drift {worst:e}");
}
