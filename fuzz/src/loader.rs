//! Fuzz bytes → scenario text → `Scenario::from_toml_str`.
//!
//! First byte even: structured mutations of a shipped scenario (values replaced by special
//! tokens or perturbed numbers, lines deleted, duplicated, moved, sections inserted, the
//! text truncated or spliced with raw bytes). Odd: the remaining bytes as text.

use tst_controller::Controller;
use tst_sim::flight::controller_config;
use tst_sim::scenario::Scenario;
use tst_sim::sim::{Policy, RunOptions, Simulation};

use crate::tape::Tape;

/// The shipped scenarios.
pub const SHIPPED: [&str; 3] = [
    include_str!("../../scenarios/detumble.toml"),
    include_str!("../../scenarios/tumbling.toml"),
    include_str!("../../scenarios/free_space.toml"),
];

/// Values a mutation may put where a value was.
pub const TOKENS: [&str; 44] = [
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "0",
    "-0.0",
    "0.0",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "4.9e-324",
    "1e-320",
    "-1",
    "-1.0",
    "99999999999999999999",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "-4294967297",
    "true",
    "\"x\"",
    "\"\"",
    "[]",
    "[1.0]",
    "[1.0, 2.0]",
    "[nan, 0.0, 0.0]",
    "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]",
    "[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
    "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]",
    "[[1e308, 1e308, 0.0], [1e308, 1e308, 0.0], [0.0, 0.0, 1e308]]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "\"rk4\"",
    "\"adaptive\"",
    "\"planar\"",
    "\"point-point\"",
    "\"point-rigid\"",
    "1e3",
    "0.001",
    "1e-12",
    "2000.0",
    "5e4",
];

/// Lines or sections a mutation may insert.
pub const EXTRA: [&str; 10] = [
    "unknown = 1",
    "[unknown]",
    "[[tug.thrust.schedule]]\nstart_s = 0.0\nend_s = 10.0\nthrust_n = 5.0",
    "[[tug.thrust.schedule]]\nstart_s = 5.0\nend_s = 1.0\nthrust_n = 5.0",
    "[tug.offset]\nactuated = true\naxes_b1 = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\ninitial_m = [0.1, 0.0]\ncommand_m = [0.2, 0.0]\ntravel_m = 0.5\nmax_rate_m_s = 0.1\ntau_s = 0.5",
    "[controller]\nnominal_debris_inertia_kg_m2 = [[1000.0, 0.0, 0.0], [0.0, 1200.0, 0.0], [0.0, 0.0, 1000.0]]",
    "[controller]",
    "[initial]\nsystem_rate_deg_s = [0.0, 0.0, 1.0]",
    "initial_slack_m = 1.0",
    "model = \"planar\"",
];

/// One structured mutation of `text` (line-based).
fn mutate(tape: &mut Tape, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let n = lines.len();
    let k = usize::from(tape.u16()) % n;
    match tape.u8() % 8 {
        0 | 1 => {
            // replace the value of a `key = value` line
            let tok = TOKENS[usize::from(tape.u8()) % TOKENS.len()];
            if let Some(line) = lines.get_mut(k) {
                if let Some((key, _)) = line.split_once('=') {
                    *line = format!("{key}= {tok}");
                }
            }
        }
        2 => {
            // perturb a number in a line
            if let Some(line) = lines.get_mut(k) {
                *line = perturb_number(tape, line);
            }
        }
        3 => {
            lines.remove(k);
        }
        4 => {
            let l = lines[k].clone();
            let to = usize::from(tape.u16()) % (n + 1);
            if tape.u8().is_multiple_of(2) {
                lines.remove(k);
                lines.insert(to.min(lines.len()), l);
            } else {
                lines.insert(to, l);
            }
        }
        5 => {
            let extra = EXTRA[usize::from(tape.u8()) % EXTRA.len()];
            let to = usize::from(tape.u16()) % (n + 1);
            lines.insert(to, extra.to_string());
        }
        6 => {
            // truncate the whole text at a byte (on a char boundary)
            let joined = lines.join("\n");
            let mut at = usize::from(tape.u16()) % (joined.len() + 1);
            while !joined.is_char_boundary(at) {
                at -= 1;
            }
            return joined[..at].to_string();
        }
        _ => {
            // splice raw bytes into a line
            let len = usize::from(tape.u8() % 16);
            let raw = String::from_utf8_lossy(tape.bytes(len)).into_owned();
            if let Some(line) = lines.get_mut(k) {
                let mut at = usize::from(tape.u8()) % (line.len() + 1);
                while !line.is_char_boundary(at) {
                    at -= 1;
                }
                line.insert_str(at, &raw);
            }
        }
    }
    lines.join("\n")
}

/// Replace the first number of `line` by a scaled, negated or raw-bits version of it.
fn perturb_number(tape: &mut Tape, line: &str) -> String {
    let Some(start) = line.find(|c: char| c.is_ascii_digit()) else {
        return line.to_string();
    };
    let end = line[start..]
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+')))
        .map_or(line.len(), |e| start + e);
    let Ok(v) = line[start..end].parse::<f64>() else {
        return line.to_string();
    };
    let w = match tape.u8() % 6 {
        0 => -v,
        1 => v * 1e10,
        2 => v * 1e-10,
        3 => v * f64::from(tape.u8() as i8) / 16.0,
        4 => v + f64::from(tape.u8() as i8),
        _ => f64::from_bits(tape.u64()),
    };
    // `{:?}` keeps the value exact and always writes a float (`1.0`, `1e300`)
    format!("{}{w:?}{}", &line[..start], &line[end..])
}

/// The scenario text the fuzz bytes decode to.
pub fn decode(data: &[u8]) -> String {
    let mut tape = Tape::new(data);
    let mode = tape.u8();
    if mode % 2 == 1 {
        return String::from_utf8_lossy(tape.bytes(usize::MAX)).into_owned();
    }
    let mut text = SHIPPED[usize::from(mode / 2) % SHIPPED.len()].to_string();
    for _ in 0..(tape.u8() % 6 + 1) {
        text = mutate(&mut tape, &text);
    }
    text
}

/// Panic unless the loader's answer on `text` is a field-naming error or a usable scenario.
pub fn check(text: &str) {
    match Scenario::from_toml_str(text) {
        Err(e) => {
            assert!(
                !e.field.is_empty() && e.field != "." && !e.reason.is_empty(),
                "error without a field: {e:?}"
            );
        }
        Ok(s) => usable(&s),
    }
}

/// An accepted scenario re-validates, round-trips through TOML, and builds everything a
/// run needs without a panic (the controller may still refuse its configuration: that is
/// an error value).
fn usable(s: &Scenario) {
    assert!(Scenario::from_file(s.file.clone()).is_ok());
    let again = toml::to_string(&s.file).unwrap_or_else(|e| panic!("serialise: {e}"));
    match Scenario::from_toml_str(&again) {
        Ok(t) => assert_eq!(t.file, s.file, "round trip changed the scenario"),
        Err(e) => panic!("round trip rejected: {e}\n{again}"),
    }
    let _ = s.integrator();
    let _ = s.gravity();
    let _ = s.model_params();
    let _ = s.initial_state();
    let _ = s.nominal_tension_n();
    for offset in [false, true] {
        let _ = Controller::new(controller_config(s, offset));
    }
    let _ = Simulation::new(
        s,
        RunOptions {
            seed: 1,
            policy: Policy::Hold,
        },
    );
}

/// The fuzz entry point.
pub fn run(data: &[u8]) {
    check(&decode(data));
}
