//! No function in `controller/src` (its sub-folders included) is longer than 100 lines
//! (issue 11: the tick as stages, not one long function). Counted from the `fn` line to
//! its closing brace.

use std::fs;
use std::path::Path;

/// [-] longest function allowed, in lines.
const MAX_LINES: usize = 100;

/// The code of a line without string/char literals and `//` comments (enough for brace
/// counting in this crate's style).
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        match (in_str, c) {
            (true, '\\') => {
                chars.next();
            }
            (true, '"') => in_str = false,
            (true, _) => {}
            (false, '"') => in_str = true,
            (false, '\'') => {
                // a char literal like '{' (a lifetime has no closing quote two chars on)
                let rest: String = chars.clone().take(3).collect();
                if rest.chars().nth(1) == Some('\'') {
                    chars.next();
                    chars.next();
                } else if rest.starts_with('\\') && rest.chars().nth(2) == Some('\'') {
                    chars.next();
                    chars.next();
                    chars.next();
                }
            }
            (false, '/') if chars.peek() == Some(&'/') => break,
            (false, _) => out.push(c),
        }
    }
    out
}

fn is_fn_line(line: &str) -> bool {
    let t = line.trim_start();
    let t = t.strip_prefix("pub(crate) ").unwrap_or(t);
    let t = t.strip_prefix("pub ").unwrap_or(t);
    let t = t.strip_prefix("const ").unwrap_or(t);
    t.starts_with("fn ")
}

/// (name, first line, length) of every function with a body in `src`.
fn functions(src: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = src.lines().collect();
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if !is_fn_line(line) {
            continue;
        }
        let name = line
            .split("fn ")
            .nth(1)
            .and_then(|s| s.split(['(', '<']).next())
            .unwrap_or("?")
            .to_string();
        let mut depth = 0i32;
        let mut started = false;
        for (j, l) in lines.iter().enumerate().skip(i) {
            let code = code_of(l);
            if !started && code.contains(';') && !code.contains('{') {
                break; // a declaration without a body
            }
            for c in code.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        started = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if started && depth == 0 {
                found.push((name.clone(), i + 1, j - i + 1));
                break;
            }
        }
    }
    found
}

/// Every `.rs` file under `dir`, its sub-folders (the stages, the pre-check) included.
fn rust_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in fs::read_dir(dir).expect("a source folder") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            out.extend(rust_files(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    out
}

#[test]
fn the_counter_measures_a_known_function() {
    let src = "fn a() {\n    let s = \"}\";\n    if x { '{' } else { '}' }\n}\nfn b();\n";
    assert_eq!(functions(src), vec![("a".to_string(), 1, 4)]);
}

#[test]
fn no_function_in_the_controller_is_longer_than_100_lines() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut longest = (0, String::new());
    let mut too_long = Vec::new();
    let mut files = 0;
    for path in rust_files(&dir) {
        files += 1;
        let src = fs::read_to_string(&path).expect("a source file");
        for (name, line, len) in functions(&src) {
            let at = format!("{}:{line} {name}", path.display());
            if len > longest.0 {
                longest = (len, at.clone());
            }
            if len > MAX_LINES {
                too_long.push(format!("{at}: {len} lines"));
            }
        }
    }
    assert!(files >= 20, "found only {files} source files in {dir:?}");
    eprintln!("longest function: {} lines, {}", longest.0, longest.1);
    assert!(too_long.is_empty(), "{too_long:#?}");
}
