//! The flight crates' modules import one way: the file-level module graph of
//! `tst-controller`, `tst-hal`, `tst-link` and the board firmware (`board/src`, its own
//! workspace, read here as files) has no cycle, and the controller's modules import only
//! from the layers below them and the stages before them, in the tick's order
//! (`docs/architecture.md` §3). The checker is `tst_testkit::modgraph`, tested on
//! synthetic cycles in `tests/modgraph.rs`; the simulator's own graph is checked in
//! `sim/tests/module_graph.rs`.

use std::path::PathBuf;

use tst_testkit::modgraph::ModuleGraph;

fn graph(root: &str) -> ModuleGraph {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(root);
    ModuleGraph::of_crate(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_acyclic(root: &str, min_edges: usize) {
    let g = graph(root);
    assert!(
        g.edge_count() >= min_edges,
        "{root}: suspiciously few edges:\n{g}"
    );
    if let Some(c) = g.cycle() {
        panic!("{root}: import cycle: {}\n\nthe graph:\n{g}", c.join(" → "));
    }
}

#[test]
fn the_controller_modules_form_no_import_cycle() {
    assert_acyclic("../controller/src/lib.rs", 40);
}

#[test]
fn the_hal_modules_form_no_import_cycle() {
    assert_acyclic("../hal/src/lib.rs", 5);
}

#[test]
fn the_link_modules_form_no_import_cycle() {
    assert_acyclic("../link/src/lib.rs", 3);
}

#[test]
fn the_board_library_and_binary_form_no_import_cycle() {
    assert_acyclic("../board/src/lib.rs", 3);
    assert_acyclic("../board/src/main.rs", 0);
}

/// [-] the controller's layers, bottom first, and within the stages the tick's order: a
/// module may import only modules of a lower rank (or of its own group: a module and its
/// children). `None` for the crate root, which re-exports everything.
fn controller_rank(module: &str) -> Option<(u32, &'static str)> {
    const ORDER: [(&str, u32); 18] = [
        // bottom: import nothing of the crate
        ("math", 0),
        ("types", 0),
        ("config", 0),
        ("plant", 10),
        // the stages, in tick order (the pre-check, stage 7, sits above them all)
        ("stages::time", 21),
        ("stages::gate", 22),
        ("stages::estimator", 23),
        ("stages::measures", 24),
        ("stages::tracking", 25),
        ("stages::supervisor", 26),
        ("stages::offset_law", 28),
        ("stages::reel_law", 29),
        ("precheck", 30),
        ("telemetry", 31),
        ("params", 40),
        ("controller", 50),
        ("runner", 60),
        ("stages", 20),
    ];
    let path = module.strip_prefix("crate::")?;
    ORDER
        .iter()
        .filter(|(group, _)| path == *group || path.starts_with(&format!("{group}::")))
        .max_by_key(|(group, _)| group.len())
        .map(|(group, rank)| (*rank, *group))
}

#[test]
fn the_controller_modules_import_only_lower_layers_and_earlier_stages() {
    let g = graph("../controller/src/lib.rs");
    let mut wrong = Vec::new();
    for m in g.modules().filter(|m| !m.ends_with("::tests")) {
        let Some((rank, group)) = controller_rank(m) else {
            continue;
        };
        for d in g.edges_from(m) {
            let Some((d_rank, d_group)) = controller_rank(d) else {
                wrong.push(format!("{m} → {d} (the crate root)"));
                continue;
            };
            if d_group != group && d_rank >= rank {
                wrong.push(format!("{m} → {d}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the layers: {wrong:#?}\n\n{g}"
    );
    for bottom in ["crate::math", "crate::types", "crate::config"] {
        let deps: Vec<&str> = g.edges_from(bottom).collect();
        assert!(deps.is_empty(), "{bottom} imports {deps:?}");
    }
    let plant: Vec<&str> = g.edges_from("crate::plant").collect();
    assert_eq!(plant, ["crate::config"], "plant imports {plant:?}");
}
