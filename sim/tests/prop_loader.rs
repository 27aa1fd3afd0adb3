//! Property: the scenario loader never panics, and always answers with an error that names
//! a field or with a usable scenario.
//!
//! A case is one `Scenario::from_toml_str` call on either arbitrary text (any bytes, read
//! as UTF-8 lossily, or TOML-looking fragments) or a shipped scenario after 1–5 structured
//! mutations: a value replaced by a special token (`nan`, `inf`, `1e309`, `-0.0`, huge
//! integers, strings, arrays of the wrong shape, inline tables, dates), a number negated,
//! scaled or replaced by raw f64 bits, a line deleted, duplicated or moved (into another
//! table), a section or unknown key inserted, the text truncated, raw bytes spliced in.
//! 100,000 cases.
//!
//! Checked: an `Err` has a non-empty `field` that is not the document root `.`, and a
//! non-empty reason; an `Ok` re-validates, survives a TOML round trip unchanged, and gives
//! the model parameters, the initial state and a controller configuration without a panic.

use proptest::collection::vec;
use proptest::prelude::*;
use tst_controller::Controller;
use tst_sim::flight::controller_config;
use tst_sim::scenario::Scenario;

const SHIPPED: [&str; 3] = [
    include_str!("../../scenarios/detumble.toml"),
    include_str!("../../scenarios/tumbling.toml"),
    include_str!("../../scenarios/free_space.toml"),
];

const TOKENS: [&str; 44] = [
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
    "1e309",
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

const EXTRA: [&str; 10] = [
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

#[derive(Debug, Clone)]
enum Number {
    Negate,
    Scale(i8),
    Shift(i8),
    Bits(u64),
}

#[derive(Debug, Clone)]
enum Mutation {
    /// replace the value of line `.0` by `TOKENS[.1]`
    Token(usize, usize),
    /// change the first number of line `.0`
    Number(usize, Number),
    Delete(usize),
    Duplicate(usize, usize),
    Move(usize, usize),
    Insert(usize, usize),
    /// cut the text at this fraction (of 65536)
    Truncate(u16),
    /// splice text into line `.0` at char `.1`
    Splice(usize, usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let line = any::<usize>();
    let number = prop_oneof![
        Just(Number::Negate),
        any::<i8>().prop_map(Number::Scale),
        any::<i8>().prop_map(Number::Shift),
        any::<u64>().prop_map(Number::Bits),
    ];
    prop_oneof![
        4 => (line, 0..TOKENS.len()).prop_map(|(l, t)| Mutation::Token(l, t)),
        3 => (line, number).prop_map(|(l, n)| Mutation::Number(l, n)),
        1 => line.prop_map(Mutation::Delete),
        1 => (line, line).prop_map(|(a, b)| Mutation::Duplicate(a, b)),
        1 => (line, line).prop_map(|(a, b)| Mutation::Move(a, b)),
        1 => (line, 0..EXTRA.len()).prop_map(|(a, b)| Mutation::Insert(a, b)),
        1 => any::<u16>().prop_map(Mutation::Truncate),
        1 => (line, line, "\\PC{0,8}").prop_map(|(a, b, s)| Mutation::Splice(a, b, s)),
    ]
}

fn perturb_number(line: &str, n: &Number) -> String {
    let Some(start) = line.find(|c: char| c.is_ascii_digit()) else {
        return line.to_string();
    };
    let end = line[start..]
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+')))
        .map_or(line.len(), |e| start + e);
    let Ok(v) = line[start..end].parse::<f64>() else {
        return line.to_string();
    };
    let w = match *n {
        Number::Negate => -v,
        Number::Scale(s) => v * f64::from(s) / 16.0,
        Number::Shift(d) => v + f64::from(d),
        Number::Bits(b) => f64::from_bits(b),
    };
    format!("{}{w:?}{}", &line[..start], &line[end..])
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let n = lines.len();
    match m {
        Mutation::Token(l, t) => {
            let line = &mut lines[l % n];
            if let Some((key, _)) = line.split_once('=') {
                *line = format!("{key}= {}", TOKENS[*t]);
            }
        }
        Mutation::Number(l, num) => lines[l % n] = perturb_number(&lines[l % n], num),
        Mutation::Delete(l) => {
            lines.remove(l % n);
        }
        Mutation::Duplicate(a, b) => {
            let l = lines[a % n].clone();
            lines.insert(b % (n + 1), l);
        }
        Mutation::Move(a, b) => {
            let l = lines.remove(a % n);
            lines.insert(b % n, l);
        }
        Mutation::Insert(a, e) => lines.insert(a % (n + 1), EXTRA[*e].to_string()),
        Mutation::Truncate(f) => {
            let joined = lines.join("\n");
            let mut at = joined.len() * usize::from(*f) / 65536;
            while !joined.is_char_boundary(at) {
                at -= 1;
            }
            return joined[..at].to_string();
        }
        Mutation::Splice(l, at, s) => {
            let line = &mut lines[l % n];
            let mut at = at % (line.len() + 1);
            while !line.is_char_boundary(at) {
                at -= 1;
            }
            line.insert_str(at, s);
        }
    }
    lines.join("\n")
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (0..SHIPPED.len(), vec(mutation(), 1..=5)).prop_map(|(k, ms)| {
            ms.iter().fold(SHIPPED[k].to_string(), |t, m| apply(&t, m))
        }),
        1 => vec(any::<u8>(), 0..256).prop_map(|b| String::from_utf8_lossy(&b).into_owned()),
        1 => "(\\[[a-z.]{0,12}\\]\n|[a-z_]{1,12} = (-?[0-9.e]{1,8}|\"[a-z]{0,4}\"|\\[[0-9., ]{0,12}\\]|true)\n){0,12}",
    ]
}

/// Panic-free answer check; `Err` describes what is wrong with it.
fn check(text: &str) -> Result<bool, String> {
    match Scenario::from_toml_str(text) {
        Err(e) => {
            if e.field.is_empty() || e.field == "." || e.reason.is_empty() {
                Err(format!("error without a field: {e:?}"))
            } else {
                Ok(false)
            }
        }
        Ok(s) => {
            Scenario::from_file(s.file.clone())
                .map_err(|e| format!("accepted, then rejected: {e}"))?;
            let again = toml::to_string(&s.file).map_err(|e| format!("serialise: {e}"))?;
            let t = Scenario::from_toml_str(&again)
                .map_err(|e| format!("round trip rejected: {e}\n{again}"))?;
            if t.file != s.file {
                return Err(format!("round trip changed the scenario:\n{again}"));
            }
            let _ = s.model_params();
            let _ = s.initial_state();
            let _ = s.integrator();
            for offset in [false, true] {
                let _ = Controller::new(controller_config(&s, offset));
            }
            Ok(true)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 100_000,
        max_shrink_iters: 2_000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn loader_never_panics_and_answers_with_a_named_field_or_a_usable_scenario(t in text()) {
        let r = check(&t);
        prop_assert!(r.is_ok(), "{}\n--- text ---\n{t}", r.err().unwrap_or_default());
    }
}

/// The mutations are not all rejected: some mutated scenarios still load.
#[test]
fn some_mutated_scenarios_still_load_and_some_are_rejected() {
    let mut ok = 0;
    let mut err = 0;
    for k in 0..TOKENS.len() {
        let t = apply(SHIPPED[0], &Mutation::Token(40 + k, k));
        match check(&t) {
            Ok(true) => ok += 1,
            Ok(false) => err += 1,
            Err(e) => panic!("{e}"),
        }
    }
    assert!(ok > 0 && err > 0, "{ok} loaded, {err} rejected");
}

/// Found by the `scenario_loader` fuzz target: an unknown empty key at the top level gave
/// an error whose `field` was empty.
#[test]
fn an_unknown_empty_top_level_key_is_named_as_toml_writes_it() {
    for text in ["''=7", "\"\" = 1\n", "'' = 1\n"] {
        let e = Scenario::from_toml_str(text).unwrap_err();
        assert_eq!(e.field, "\"\"", "{text:?}: {e:?}");
        assert!(e.reason.contains("unknown field"), "{e:?}");
    }
}
