//! The truth the closed loop integrates, measures and lets the devices sample: one trait,
//! [`Truth`], implemented by the precise 3-D model ([`FullTruth`]) and by each simplified
//! model ([`ReducedTruth`]), so a simulation holds one truth whichever model the scenario
//! asks for.
//!
//! The loop sees every truth as the full model: its parameters, discrete state and
//! commands ([`Truth::model`]) and a full 3-D state ([`Truth::state`]). A reduced model
//! is seen through the full model of its limit (its limit parameters, its equivalent full
//! state), with which the full model's measures, devices and faults work unchanged.

use nalgebra::SVector;

use crate::integrate::{IntegrationError, Integrator, Stats};
use crate::lumped::{normalize_lumped_quaternions, LumpedModel, TetherShape};
use crate::model::{normalize_quaternions, Model, StateVec, ThrustParams};
use crate::reduced::ReducedModel;

/// What a simulation advances.
pub trait Truth {
    /// The full model the measures, the devices and the fault injection see: the model
    /// itself, or the full model of a reduced model's limit.
    fn model(&self) -> &Model;
    /// Mutable access to it: fault injection sets its discrete state, the loop its
    /// commands; both take effect at the next [`Truth::advance`].
    fn model_mut(&mut self) -> &mut Model;
    /// The full 3-D state at the current time (a reduced model's equivalent full state).
    fn state(&self) -> &StateVec;
    /// Replace the state at time `t` (a reduced model takes its projection). The discrete
    /// state is kept; the integrators resynchronise the tether mode when they next start.
    fn set_state(&mut self, t: f64, y: StateVec);
    /// Integrate from `t0` to `t1` under the model's commands and discrete state,
    /// stopping at the thrust schedule's breakpoints on the way.
    fn advance(&mut self, t0: f64, t1: f64) -> Result<Stats, IntegrationError>;
    /// The tether's shape and end loads when the truth gives the tether mass (a lumped
    /// tether); `None` for a massless tether, whose ends see one force along one line.
    fn tether_shape(&self) -> Option<TetherShape> {
        None
    }
    /// [J] total energy of the lumped model's state (bodies, beads, strain, gravity);
    /// `None` for the other truths.
    fn lumped_energy_j(&self) -> Option<f64> {
        None
    }
}

/// Integrate `t0 → t1` in pieces that end at the thrust breakpoints of `thrust(s)`:
/// `piece(s, a, b)` integrates one of them. The next breakpoint is looked up afresh after
/// each piece (no list is collected: the loop must not allocate); equal breakpoints would
/// only add empty pieces.
fn by_thrust_pieces<S>(
    s: &mut S,
    thrust: fn(&S) -> &ThrustParams,
    mut t0: f64,
    t1: f64,
    mut piece: impl FnMut(&mut S, f64, f64) -> Result<Stats, IntegrationError>,
) -> Result<Stats, IntegrationError> {
    let mut stats = Stats::default();
    loop {
        let b = thrust(s).breakpoints_in(t0, t1).fold(t1, f64::min);
        stats += piece(s, t0, b)?;
        t0 = b;
        if b >= t1 {
            return Ok(stats);
        }
    }
}

/// The precise 3-D model (SPEC §3) with its state and integrator.
#[derive(Debug, Clone)]
pub struct FullTruth {
    model: Model,
    y: StateVec,
    integrator: Integrator,
}

impl FullTruth {
    /// `model` at state `y`, its tether mode synchronised with the state.
    pub fn new(mut model: Model, y: StateVec, integrator: Integrator) -> Self {
        model.sync_modes(&y);
        Self {
            model,
            y,
            integrator,
        }
    }
}

impl Truth for FullTruth {
    fn model(&self) -> &Model {
        &self.model
    }
    fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
    fn state(&self) -> &StateVec {
        &self.y
    }
    fn set_state(&mut self, _t: f64, y: StateVec) {
        self.y = y;
    }
    fn advance(&mut self, t0: f64, t1: f64) -> Result<Stats, IntegrationError> {
        let stats = by_thrust_pieces(
            self,
            |s| &s.model.params.thrust,
            t0,
            t1,
            |s, a, b| s.integrator.advance(&mut s.model, a, &mut s.y, b),
        )?;
        normalize_quaternions(&mut self.y);
        Ok(stats)
    }
}

/// A simplified model `M` of state size `D` (SPEC §3.1) with its own state and
/// integrator, seen by the loop through the full model of its limit.
#[derive(Debug, Clone)]
pub struct ReducedTruth<M, const D: usize> {
    reduced: M,
    y: SVector<f64, D>,
    integrator: Integrator,
    /// the full model of the limit: parameters, discrete state, commands
    view: Model,
    /// the equivalent full state at the current time
    y_full: StateVec,
}

impl<M: ReducedModel<D>, const D: usize> ReducedTruth<M, D> {
    /// `reduced` started from the full state `y_full` at `t`.
    pub fn new(reduced: M, y_full: &StateVec, t: f64, integrator: Integrator) -> Self {
        let y = reduced.from_full(y_full, t);
        let y_full = reduced.to_full(&y, t);
        let mut view = Model::new(reduced.limit_params());
        view.sync_modes(&y_full);
        Self {
            reduced,
            y,
            integrator,
            view,
            y_full,
        }
    }
}

impl<M: ReducedModel<D>, const D: usize> Truth for ReducedTruth<M, D> {
    fn model(&self) -> &Model {
        &self.view
    }
    fn model_mut(&mut self) -> &mut Model {
        &mut self.view
    }
    fn state(&self) -> &StateVec {
        &self.y_full
    }
    fn set_state(&mut self, t: f64, y: StateVec) {
        self.y = self.reduced.from_full(&y, t);
        self.y_full = self.reduced.to_full(&self.y, t);
    }
    fn advance(&mut self, t0: f64, t1: f64) -> Result<Stats, IntegrationError> {
        // the discrete state and commands the loop set on the view drive the model
        self.reduced.core_mut().discrete = self.view.discrete;
        self.reduced.set_commands(self.view.commands);
        let stats = by_thrust_pieces(
            self,
            |s| &s.view.params.thrust,
            t0,
            t1,
            |s, a, b| s.integrator.advance(&mut s.reduced, a, &mut s.y, b),
        )?;
        self.y_full = self.reduced.to_full(&self.y, t1);
        self.view.discrete = self.reduced.core().discrete;
        Ok(stats)
    }
}

/// The full model with a lumped-mass tether ([`LumpedModel`]) of `(D − 32)/6` beads, its
/// state and integrator. The loop sees its full model and the 32-component part of its
/// state; the tether's shape comes through [`Truth::tether_shape`].
#[derive(Debug, Clone)]
pub struct LumpedTruth<const D: usize, const E: usize> {
    lumped: LumpedModel<D, E>,
    y: SVector<f64, D>,
    /// the full model's part of `y`
    y32: StateVec,
    integrator: Integrator,
}

impl<const D: usize, const E: usize> LumpedTruth<D, E> {
    /// `lumped` started from the full state `y32`, the beads on the straight line between
    /// the anchors, the segment modes synchronised with it.
    pub fn new(mut lumped: LumpedModel<D, E>, y32: &StateVec, integrator: Integrator) -> Self {
        let y = lumped.state_from_full(y32);
        lumped.sync_modes(&y);
        Self {
            lumped,
            y,
            y32: *y32,
            integrator,
        }
    }

    /// The lumped model.
    pub fn lumped(&self) -> &LumpedModel<D, E> {
        &self.lumped
    }

    /// The whole lumped state (bodies, winch, offsets, then the beads).
    pub fn lumped_state(&self) -> &SVector<f64, D> {
        &self.y
    }
}

impl<const D: usize, const E: usize> Truth for LumpedTruth<D, E> {
    fn model(&self) -> &Model {
        &self.lumped.model
    }
    fn model_mut(&mut self) -> &mut Model {
        &mut self.lumped.model
    }
    fn state(&self) -> &StateVec {
        &self.y32
    }
    /// A perturbed body state moves the beads back onto the straight line between the
    /// new anchors.
    fn set_state(&mut self, _t: f64, y: StateVec) {
        self.y = self.lumped.state_from_full(&y);
        self.y32 = y;
    }
    fn advance(&mut self, t0: f64, t1: f64) -> Result<Stats, IntegrationError> {
        let stats = by_thrust_pieces(
            self,
            |s| &s.lumped.model.params.thrust,
            t0,
            t1,
            |s, a, b| s.integrator.advance(&mut s.lumped, a, &mut s.y, b),
        )?;
        normalize_lumped_quaternions(&mut self.y);
        self.y32 = LumpedModel::<D, E>::bodies_state(&self.y);
        Ok(stats)
    }
    fn tether_shape(&self) -> Option<TetherShape> {
        Some(self.lumped.shape(&self.y))
    }
    fn lumped_energy_j(&self) -> Option<f64> {
        Some(self.lumped.energy_j(&self.y))
    }
}
