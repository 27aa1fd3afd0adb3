//! The simulator's modules import one way: the module graph of the library, of the
//! `tst-sim` binary and of its link (`tst-link`) has no cycle, and the bottom layers take their own section of the
//! scenario, never the validated `Scenario`; `animate`, a study, takes only the scenario and
//! the plots' fonts (`docs/architecture.md`). The checker itself
//! is tested on synthetic cycles in `testkit/tests/modgraph.rs`.

use std::path::PathBuf;

use tst_testkit::modgraph::ModuleGraph;

fn graph(root: &str) -> ModuleGraph {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(root);
    ModuleGraph::of_crate(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_library_modules_form_no_import_cycle() {
    let g = graph("src/lib.rs");
    assert!(g.edge_count() > 50, "suspiciously few edges:\n{g}");
    if let Some(c) = g.cycle() {
        panic!("import cycle: {}\n\nthe graph:\n{g}", c.join(" → "));
    }
}

#[test]
fn the_binary_modules_form_no_import_cycle() {
    let g = graph("src/bin/tst-sim/main.rs");
    if let Some(c) = g.cycle() {
        panic!("import cycle: {}\n\nthe graph:\n{g}", c.join(" → "));
    }
}

#[test]
fn the_link_crate_forms_no_import_cycle() {
    let g = graph("../link/src/lib.rs");
    if let Some(c) = g.cycle() {
        panic!("import cycle: {}\n\nthe graph:\n{g}", c.join(" → "));
    }
}

#[test]
fn the_scenario_schema_imports_nothing_of_the_crate() {
    let g = graph("src/lib.rs");
    let deps: Vec<&str> = g.edges_from("crate::scenario::schema").collect();
    assert!(deps.is_empty(), "scenario::schema imports {deps:?}");
}

#[test]
fn the_lower_layers_take_their_section_not_the_scenario() {
    let g = graph("src/lib.rs");
    let lower = |m: &str| {
        [
            "integrate",
            "model",
            "lumped",
            "reduced",
            "truth",
            "devices",
            "faults",
        ]
        .iter()
        .any(|l| m == format!("crate::{l}") || m.starts_with(&format!("crate::{l}::")))
    };
    for m in g.modules().filter(|m| lower(m)) {
        for d in g.edges_from(m) {
            assert!(
                !d.starts_with("crate::scenario") || d == "crate::scenario::schema",
                "{m} imports {d}"
            );
        }
    }
}

#[test]
fn animate_takes_only_the_scenario_and_the_plot_fonts() {
    // a study (docs/architecture.md): it reads a run's outputs, and of the rest of the
    // crate uses only the scenario (the scene of a scenario file) and `plots` (the fonts)
    let g = graph("src/lib.rs");
    let inside = |m: &str| m == "crate::animate" || m.starts_with("crate::animate::");
    for m in g.modules().filter(|m| inside(m)) {
        for d in g.edges_from(m).filter(|d| !inside(d)) {
            assert!(
                d == "crate::scenario" || d == "crate::plots",
                "{m} imports {d}"
            );
        }
    }
}
