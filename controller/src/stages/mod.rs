//! The stages of the tick, in the order they run (`docs/architecture.md` §3): each owns
//! its state and its parameters and passes plain data on. A stage imports only the layers
//! below it (`math`, `types`, `config`, `plant`) and the stages before it.

pub mod time;

pub mod gate;

pub mod estimator;

pub mod measures;

pub mod tracking;

pub mod supervisor;

pub mod offset_law;

pub mod reel_law;
