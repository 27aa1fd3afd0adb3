//! Helpers shared by the physics tests.
#![allow(dead_code)]

use std::path::PathBuf;

use tst_sim::scenario::Scenario;

/// Path of a scenario in the repository's `scenarios/` folder.
pub fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

/// Load a scenario of the repository.
pub fn load(name: &str) -> Scenario {
    match Scenario::load(&scenario_path(name)) {
        Ok(s) => s,
        Err(e) => panic!("{name}: {e}"),
    }
}

/// Text of a scenario of the repository.
pub fn text(name: &str) -> String {
    std::fs::read_to_string(scenario_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}
