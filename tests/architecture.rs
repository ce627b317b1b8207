//! The module graph of ARCHITECTURE.md, drawn from the code: every `crate::MODULE` path in a
//! top-level module's non-test code is an edge. The graph must have no cycle, and the block
//! between the markers in ARCHITECTURE.md must be exactly the graph drawn here (the failure
//! message prints the block to paste). Inside every folder, at any depth, the files must not
//! form a cycle either: a file's `super::x` or `crate::folder::x` path names its sibling `x`,
//! or the sibling `mod.rs` re-exports the item `x` from.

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

/// The identifiers a `use` tree or path starts with, after a prefix: `a::b` gives `a`,
/// `{a, b::c, d as e}` gives `a`, `b`, `d`.
fn heads(rest: &str) -> Vec<String> {
    let ident = |t: &str| -> String {
        t.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let Some(group) = rest.strip_prefix('{') else {
        return vec![ident(rest)];
    };
    let (mut depth, mut entry, mut out) = (0usize, String::new(), Vec::new());
    for c in group.chars() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(ident(&entry));
                entry.clear();
                continue;
            }
            _ => {}
        }
        entry.push(c);
    }
    out.push(ident(&entry));
    out.retain(|h| !h.is_empty());
    out
}

/// The graph of one folder's files (`name` and text of each `.rs` file, `mod` for `mod.rs`,
/// and the sub-folders by name with empty text): an edge from a file to each sibling it names
/// through `super::` or `crate::<folder>::`, directly or by an item `mod.rs` re-exports from it.
fn folder_graph(folder: &str, files: &[(String, String)]) -> Graph {
    let siblings: BTreeSet<&str> = files
        .iter()
        .map(|(n, _)| n.as_str())
        .filter(|n| *n != "mod")
        .collect();
    let mut reexported: BTreeMap<String, String> = BTreeMap::new();
    for (_, text) in files.iter().filter(|(n, _)| n == "mod") {
        for line in non_test_lines(text).0 {
            let line = line.trim_start();
            let Some(tree) = ["pub use ", "pub(crate) use ", "use "]
                .iter()
                .find_map(|p| line.strip_prefix(p))
            else {
                continue;
            };
            let Some((from, items)) = tree.split_once("::") else {
                continue;
            };
            if siblings.contains(from) {
                for item in heads(items) {
                    reexported.insert(item, from.to_string());
                }
            }
        }
    }
    let full_prefix = format!("crate::{folder}::");
    let mut g = Graph::new();
    for (name, text) in files.iter().filter(|(n, _)| n != "mod") {
        let deps = g.entry(name.clone()).or_default();
        for line in non_test_lines(text).0 {
            if line.trim_start().starts_with("//") {
                continue;
            }
            for prefix in ["super::", full_prefix.as_str()] {
                for (i, _) in line.match_indices(prefix) {
                    if prefix == "super::" && line[..i].ends_with("::") {
                        continue; // `super::super::` or a longer path: not this folder
                    }
                    for head in heads(&line[i + prefix.len()..]) {
                        let to = if siblings.contains(head.as_str()) {
                            Some(head)
                        } else {
                            reexported.get(&head).cloned()
                        };
                        if let Some(to) = to.filter(|t| t != name) {
                            deps.insert(to);
                        }
                    }
                }
            }
        }
    }
    g
}

/// Every folder of `src/` (but the binary's `cli/`) at any depth, by its path from `src/`, with
/// its files for [`folder_graph`]; test-only files are left out.
fn folders() -> Vec<(String, Vec<(String, String)>)> {
    fn walk(dir: &Path, rel: &str, out: &mut Vec<(String, Vec<(String, String)>)>) {
        let mut files = Vec::new();
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .expect("folder")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in &entries {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                walk(p, &format!("{rel}::{name}"), out);
                files.push((name, String::new()));
            } else if p.extension().is_some_and(|e| e == "rs") {
                files.push((name, std::fs::read_to_string(p).expect("source")));
            }
        }
        let test_only: BTreeSet<String> = files
            .iter()
            .filter(|(n, _)| n == "mod")
            .flat_map(|(_, t)| non_test_lines(t).1)
            .collect();
        files.retain(|(n, _)| !test_only.contains(n));
        out.push((rel.to_string(), files));
    }
    let mut out = Vec::new();
    for m in modules() {
        let dir = src().join(&m);
        if dir.is_dir() {
            walk(&dir, &m, &mut out);
        }
    }
    out
}

#[test]
fn no_folder_has_a_cycle_between_its_files() {
    let folders = folders();
    assert!(
        folders.iter().any(|(f, _)| f == "output") && folders.iter().any(|(f, _)| f == "points"),
        "{:?}",
        folders.iter().map(|(f, _)| f).collect::<Vec<_>>()
    );
    for (folder, files) in &folders {
        let g = folder_graph(folder, files);
        assert_eq!(
            cycle(&g),
            None,
            "a dependency cycle between the files of src/{folder}: {g:?}"
        );
    }
}

#[test]
fn the_folder_graph_sees_siblings_through_super_and_reexports() {
    let files = |format: &str| {
        vec![
            (
                "mod".to_string(),
                "mod format;\nmod gltf;\npub use gltf::{write_gltf, Look};\n".to_string(),
            ),
            ("format".to_string(), format.to_string()),
            (
                "gltf".to_string(),
                "use super::format::MeshFormat;\n".to_string(),
            ),
        ]
    };
    // The cycle output/ had: format.rs used gltf's Look, gltf.rs format's MeshFormat.
    for format in [
        "use super::gltf::Look;\n",
        "use super::{error::WriteError, gltf::Look};\n",
        "use super::Look;\n",
        "use crate::output::Look;\n",
    ] {
        let g = folder_graph("output", &files(format));
        assert!(cycle(&g).is_some(), "{format}: {g:?}");
    }
    // Comments, tests and longer paths are not edges.
    for format in [
        "/// [`Look`](super::gltf::Look)\n",
        "#[cfg(test)]\nmod tests {\n    use super::gltf::Look;\n}\n",
        "use super::super::gltf::Look;\n",
    ] {
        let g = folder_graph("output", &files(format));
        assert_eq!(cycle(&g), None, "{format}: {g:?}");
    }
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
