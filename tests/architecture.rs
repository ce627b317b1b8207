//! The module graph of ARCHITECTURE.md, drawn from the code: every `crate::MODULE` path in a
//! top-level module's non-test code is an edge. The graph must have no cycle, and the block
//! between the markers in ARCHITECTURE.md must be exactly the graph drawn here (the failure
//! message prints the block to paste).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const BEGIN: &str = "<!-- module graph: begin -->";
const END: &str = "<!-- module graph: end -->";

type Graph = BTreeMap<String, BTreeSet<String>>;

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The library's top-level modules: the files and folders of `src/` but the crate roots and
/// the binary's `cli/`.
fn modules() -> Vec<String> {
    let mut mods: Vec<String> = std::fs::read_dir(src())
        .expect("src/")
        .map(|e| e.expect("entry").path())
        .filter_map(|p| {
            let name = p.file_stem()?.to_str()?.to_string();
            let keep = p.is_dir() || p.extension().is_some_and(|e| e == "rs");
            (keep && !["lib", "main", "cli"].contains(&name.as_str())).then_some(name)
        })
        .collect();
    mods.sort();
    mods.dedup();
    mods
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("folder") {
        let p = entry.expect("entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The lines of `text` outside `#[cfg(test)]` items (an inline `mod x { .. }` is skipped to its
/// closing brace, any other item for one line), and the names of `#[cfg(test)] mod x;` files.
fn non_test_lines(text: &str) -> (Vec<&str>, Vec<String>) {
    let mut lines = Vec::new();
    let mut test_files = Vec::new();
    let mut it = text.lines();
    while let Some(line) = it.next() {
        if line.trim() != "#[cfg(test)]" {
            lines.push(line);
            continue;
        }
        let Some(item) = it.next() else { break };
        let item = item.trim();
        if let Some(name) = item
            .strip_prefix("mod ")
            .or_else(|| item.strip_prefix("pub mod "))
            .or_else(|| item.strip_prefix("pub(crate) mod "))
        {
            if let Some(file) = name.strip_suffix(';') {
                test_files.push(file.to_string());
                continue;
            }
            let mut depth = item.matches('{').count() as i64 - item.matches('}').count() as i64;
            while depth > 0 {
                let Some(l) = it.next() else { break };
                depth += l.matches('{').count() as i64 - l.matches('}').count() as i64;
            }
        }
    }
    (lines, test_files)
}

fn graph() -> Graph {
    let mods = modules();
    let mut g = Graph::new();
    for m in &mods {
        let dir = src().join(m);
        let mut files = Vec::new();
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        } else {
            files.push(src().join(format!("{m}.rs")));
        }
        let mut excluded = BTreeSet::new();
        let mut texts = Vec::new();
        for f in &files {
            texts.push((f.clone(), std::fs::read_to_string(f).expect("source")));
        }
        for (f, text) in &texts {
            let (_, test_files) = non_test_lines(text);
            let folder = if f.file_name().is_some_and(|n| n == "mod.rs") {
                f.parent().expect("folder").to_path_buf()
            } else {
                f.with_extension("")
            };
            for t in test_files {
                excluded.insert(folder.join(format!("{t}.rs")));
                excluded.insert(folder.join(&t).join("mod.rs"));
            }
        }
        let deps = g.entry(m.clone()).or_default();
        for (f, text) in &texts {
            if excluded.contains(f) {
                continue;
            }
            for line in non_test_lines(text).0 {
                if line.trim_start().starts_with("//") {
                    continue;
                }
                for (i, _) in line.match_indices("crate::") {
                    let rest = &line[i + "crate::".len()..];
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    if name != *m && mods.contains(&name) {
                        deps.insert(name);
                    }
                }
            }
        }
    }
    g
}

fn render(g: &Graph) -> String {
    let width = g.keys().map(|k| k.len()).max().unwrap_or(0);
    let mut out = String::from("```text\n");
    for (m, deps) in g {
        let deps: Vec<&str> = deps.iter().map(String::as_str).collect();
        let deps = if deps.is_empty() {
            "(nothing)".to_string()
        } else {
            deps.join(" ")
        };
        out.push_str(&format!("{m:<width$} -> {deps}\n"));
    }
    out.push_str("```\n");
    out
}

/// A cycle, if any (a depth-first search that meets a module on its own path).
fn cycle(g: &Graph) -> Option<Vec<String>> {
    fn visit(
        g: &Graph,
        m: &str,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|p| p == m) {
            let mut c = path[at..].to_vec();
            c.push(m.to_string());
            return Some(c);
        }
        if done.contains(m) {
            return None;
        }
        path.push(m.to_string());
        for d in g.get(m).into_iter().flatten() {
            if let Some(c) = visit(g, d, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    g.keys()
        .find_map(|m| visit(g, m, &mut Vec::new(), &mut done))
}

#[test]
fn the_module_graph_has_no_cycle_and_architecture_md_draws_it() {
    let g = graph();
    assert!(
        g.contains_key("pipeline") && g.contains_key("points"),
        "{g:?}"
    );
    assert_eq!(cycle(&g), None, "a dependency cycle between modules");
    let doc_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md");
    let doc = std::fs::read_to_string(&doc_path).expect("ARCHITECTURE.md");
    let drawn = doc
        .split_once(BEGIN)
        .and_then(|(_, rest)| rest.split_once(END))
        .map(|(block, _)| block.trim().to_string());
    let expected = render(&g);
    assert_eq!(
        drawn.as_deref(),
        Some(expected.trim()),
        "ARCHITECTURE.md's module graph is not the code's; between {BEGIN} and {END} it \
         should read:\n{expected}"
    );
}

#[test]
fn the_cycle_finder_finds_a_cycle_and_the_parser_skips_tests() {
    let mut g = Graph::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default();
    assert_eq!(cycle(&g), None);
    g.get_mut("c").unwrap().insert("a".into());
    assert_eq!(
        cycle(&g),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
    let text = "use crate::a;\n#[cfg(test)]\nmod t;\n#[cfg(test)]\nmod tests {\n    use \
                crate::b;\n    fn f() {}\n}\nuse crate::c;\n";
    let (lines, files) = non_test_lines(text);
    assert_eq!(lines, vec!["use crate::a;", "use crate::c;"]);
    assert_eq!(files, vec!["t".to_string()]);
}
