//! One run's draws: the dispersed scenario file and the applied values that are not in it.

use nalgebra::{Rotation3, Unit, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use tst_hal::field;

use crate::scenario::schema::{Dispersions, ScenarioFile};

use super::seeds::DISPERSION_STREAM;

/// The dispersed scenario file of one run, and the applied values that are not in it.
pub(crate) struct Applied {
    pub(crate) file: ScenarioFile,
    pub(crate) inertia_scale: f64,
    pub(crate) rate_direction_offset_deg: f64,
    pub(crate) sensor_noise_scale: f64,
}

fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    use rand::RngExt;
    2.0 * rng.random::<f64>() - 1.0
}

fn gauss3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let mut g = || -> f64 { StandardNormal.sample(rng) };
    Vector3::new(g(), g(), g())
}

/// Draw one run's parameters. The draws come in a fixed order from the run's own stream,
/// so a run is the same whatever else is drawn or dispersed elsewhere.
pub(crate) fn disperse(nominal: &ScenarioFile, d: &Dispersions, seed: u64) -> Applied {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(DISPERSION_STREAM);
    let mut f = nominal.clone();
    let j0 = nominal.debris.inertia_kg_m2;
    // an inertia that is not physical (triangle inequality) is drawn again
    let mut j = j0;
    for _ in 0..100 {
        j = j0;
        for (k, row) in j.iter_mut().enumerate() {
            row[k] = j0[k][k] * (1.0 + d.inertia_fraction * uniform(&mut rng));
        }
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let v = j0[a][b] + d.products_of_inertia_kg_m2 * uniform(&mut rng);
            j[a][b] = v;
            j[b][a] = v;
        }
        if field::inertia("debris.inertia_kg_m2", j).is_ok() {
            break;
        }
    }
    f.debris.inertia_kg_m2 = j;
    let trace = |m: &[[f64; 3]; 3]| m[0][0] + m[1][1] + m[2][2];

    let w0 = Vector3::from(nominal.debris.initial_rate_deg_s);
    let mut w = w0 * (1.0 + d.rate_magnitude_fraction * uniform(&mut rng));
    let angle = d.rate_direction_deg.to_radians() * 0.5 * (1.0 + uniform(&mut rng));
    let axis = w.cross(&gauss3(&mut rng));
    if let Some(axis) = Unit::try_new(axis, 1e-12) {
        w = Rotation3::from_axis_angle(&axis, angle) * w;
    }
    f.debris.initial_rate_deg_s = [w.x, w.y, w.z];
    let dir_offset = if w0.norm() > 0.0 && w.norm() > 0.0 {
        w0.angle(&w).to_degrees()
    } else {
        0.0
    };

    let noise = 1.0 + d.sensor_noise_fraction * uniform(&mut rng);
    let s = &mut f.sensors;
    s.pose.attitude_noise_deg *= noise;
    s.pose.position_noise_m *= noise;
    s.tension.noise_n *= noise;
    s.direction.noise_deg *= noise;
    s.tug_attitude.attitude_noise_deg *= noise;
    s.tug_attitude.rate_noise_deg_s *= noise;
    s.winch.rate_noise_m_s *= noise;

    f.tug.thrust.thrust_n *= 1.0 + d.thrust_fraction * uniform(&mut rng);
    f.offset.travel_m *= 1.0 + d.offset_travel_fraction * uniform(&mut rng);
    f.tether.ea_n *= 1.0 + d.tether_stiffness_fraction * uniform(&mut rng);
    Applied {
        inertia_scale: trace(&j) / trace(&j0),
        rate_direction_offset_deg: dir_offset,
        sensor_noise_scale: noise,
        file: f,
    }
}
