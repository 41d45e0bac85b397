//! The crate's layering, checked: the top-level modules of `src/` (`anchor`, `cpu`, `model`,
//! …) depend on each other without cycles, so each can be read knowing only those below it;
//! and inside each of them, its own submodules (`import::gltf`, `import::lbs`, …) do too.
//!
//! Dependencies are read from the source text: every `crate::<module>` (and each module of a
//! grouped `crate::{a, b::c}`) outside comments, string literals and `#[cfg(test)]` modules.
//! (`super::` never leaves a top-level module in this crate: its files' `super` is their own
//! module's.) Inside a top-level module, `super::` and `crate::` paths are resolved against
//! each file's own module; a submodule may use its parent's items (its `mod.rs`), and the
//! parent its children. A cycle fails the test with the files that make each of its edges.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The code of a file without its line comments, string literals and test modules (from the
/// first `#[cfg(test)]` on: test modules sit at the end of a file in this crate).
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = line.trim_start();
        if line.starts_with("//") {
            continue;
        }
        let mut in_string = false;
        let mut escaped = false;
        for c in line.chars() {
            if in_string {
                if escaped {
                    escaped = false;
                } else if c == '\\' {
                    escaped = true;
                } else if c == '"' {
                    in_string = false;
                }
                continue;
            }
            if c == '"' {
                in_string = true;
                continue;
            }
            out.push(c);
        }
        out.push('\n');
    }
    // A trailing comment after code.
    out.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level module a file under `src/` belongs to (`None` for `lib.rs` and `main.rs`).
fn top_module(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    match first.strip_suffix(".rs") {
        Some("lib" | "main") => None,
        Some(m) => Some(m.to_string()),
        None => Some(first),
    }
}

/// The identifier at the start of `text`.
fn leading_name(text: &str) -> String {
    text.trim_start()
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// The top-level modules named after `crate::` in `code`, one or a `{…}` group of them.
fn crate_references(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(at) = rest.find("crate::") {
        let before = rest[..at].chars().next_back();
        rest = &rest[at + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            // Each item at depth 1 of the group starts with a top-level module's name.
            let mut depth = 1;
            let mut item_start = 0;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' | ',' if depth == 1 => {
                        out.insert(leading_name(&group[item_start..i]));
                        item_start = i + 1;
                        if c == '}' {
                            break;
                        }
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
        } else {
            out.insert(leading_name(rest));
        }
    }
    out.remove("");
    out
}

/// The strongly connected components of more than one module (Tarjan's algorithm).
fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'g> {
        graph: &'g BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'g str, usize>,
        low: BTreeMap<&'g str, usize>,
        stack: Vec<&'g str>,
        on_stack: BTreeSet<&'g str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'g>(s: &mut State<'g>, v: &'g str) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        s.on_stack.insert(v);
        if let Some(next) = s.graph.get(v) {
            for w in next {
                let w = w.as_str();
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let lw = s.low[w];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if s.on_stack.contains(w) {
                    let iw = s.index[w];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on_stack.remove(w);
                component.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                s.out.push(component);
            }
        }
    }
    let mut s = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out
}

#[test]
fn the_top_level_modules_depend_on_each_other_without_cycles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let files = rust_files(&src);
    let modules: BTreeSet<String> = files.iter().filter_map(|f| top_module(&src, f)).collect();
    assert!(
        ["anchor", "cpu", "gpu", "model", "skin", "app"]
            .iter()
            .all(|m| modules.contains(*m)),
        "the crate's modules were not found under {}: {modules:?}",
        src.display()
    );
    let mut deps = Dependencies::default();
    for file in &files {
        let Some(from) = top_module(&src, file) else {
            continue;
        };
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        for to in crate_references(&code) {
            if to != from && modules.contains(&to) {
                deps.add(&from, &to, &src, file);
            }
        }
    }
    // The reader sees the crate's real edges (a reader that saw none could never fail).
    deps.assert_acyclic(&[("anchor", "model"), ("gpu", "cpu"), ("app", "backend")]);
}

/// Module dependencies, each edge with the files that make it.
#[derive(Default)]
struct Dependencies {
    graph: BTreeMap<String, BTreeSet<String>>,
    why: BTreeMap<(String, String), Vec<String>>,
}

impl Dependencies {
    /// Records that `file` (under `src`) makes module `from` depend on `to`.
    fn add(&mut self, from: &str, to: &str, src: &Path, file: &Path) {
        self.graph
            .entry(from.to_string())
            .or_default()
            .insert(to.to_string());
        let rel = file.strip_prefix(src).unwrap().display().to_string();
        self.why
            .entry((from.to_string(), to.to_string()))
            .or_default()
            .push(rel);
    }

    /// Fails unless every edge of `seen` was found (so the reader reads real edges) and the
    /// graph has no cycle; a cycle is reported with the files that make each of its edges.
    fn assert_acyclic(&self, seen: &[(&str, &str)]) {
        let graph = &self.graph;
        for (from, to) in seen {
            assert!(
                graph.get(*from).is_some_and(|d| d.contains(*to)),
                "{from} -> {to} not found: {graph:?}"
            );
        }
        let found = cycles(graph);
        let mut message = String::new();
        for component in &found {
            message += &format!("cycle among {component:?}:\n");
            for a in component {
                for b in graph[a].iter().filter(|b| component.contains(b)) {
                    let files = &self.why[&(a.clone(), b.clone())];
                    message += &format!("  {a} -> {b} ({})\n", files.join(", "));
                }
            }
        }
        assert!(found.is_empty(), "{message}");
    }
}

/// A file's module path under `src/`: `import/gltf/mod.rs` and `import/gltf.rs` are
/// `["import", "gltf"]`; `lib.rs` and `main.rs` are the root, `[]`.
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut path: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        path.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        path.pop();
    }
    path
}

/// The identifier at the very start of `text` (no leading space).
fn ident_at(text: &str) -> &str {
    let end = text
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(text.len());
    &text[..end]
}

/// Every path `code` names through `crate::` or `super::`, from the crate root: `super::`
/// resolved against `own`, the file's module; a `{…}` group gives one path per item (its
/// first name).
fn module_references(code: &str, own: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < code.len() {
        let rest = &code[at..];
        let starts_path = code[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':' || c == '$'));
        let base = if starts_path && rest.starts_with("crate::") {
            at += "crate::".len();
            Some(Vec::new())
        } else if starts_path && rest.starts_with("super::") {
            let mut base = own[..own.len().saturating_sub(1)].to_vec();
            at += "super::".len();
            while code[at..].starts_with("super::") {
                base.pop();
                at += "super::".len();
            }
            Some(base)
        } else {
            None
        };
        let Some(mut path) = base else {
            at += rest.chars().next().map_or(1, char::len_utf8);
            continue;
        };
        loop {
            let name = ident_at(&code[at..]);
            if name.is_empty() {
                break;
            }
            path.push(name.to_string());
            at += name.len();
            if !code[at..].starts_with("::") {
                break;
            }
            at += 2;
        }
        if code[at..].starts_with('{') {
            // The group alone, to its closing brace.
            let mut depth = 0;
            let end = code[at..]
                .char_indices()
                .find(|&(_, c)| {
                    depth += match c {
                        '{' => 1,
                        '}' => -1,
                        _ => 0,
                    };
                    depth == 0
                })
                .map_or(code.len(), |(i, _)| at + i + 1);
            for item in crate_references(&format!("crate::{}", &code[at..end])) {
                out.push([path.clone(), vec![item]].concat());
            }
        } else {
            out.push(path);
        }
    }
    out
}

#[test]
fn the_submodules_of_each_top_level_module_depend_on_each_other_without_cycles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let files = rust_files(&src);
    let second: BTreeSet<Vec<String>> = files
        .iter()
        .map(|f| module_path(&src, f))
        .filter(|p| p.len() >= 2)
        .map(|p| p[..2].to_vec())
        .collect();
    let mut deps = Dependencies::default();
    for file in &files {
        let own = module_path(&src, file);
        if own.len() < 2 {
            continue;
        }
        let from = own[..2].join("::");
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        for target in module_references(&code, &own) {
            if target.len() < 2 || target[0] != own[0] || !second.contains(&target[..2]) {
                continue;
            }
            let to = target[..2].join("::");
            if to != from {
                deps.add(&from, &to, &src, file);
            }
        }
    }
    // The reader sees real edges, through `super::` and through `crate::`.
    deps.assert_acyclic(&[
        ("import::lbs", "import::gltf"),
        ("import::dqs", "import::lbs"),
        ("gpu::engine", "gpu::pipelines"),
    ]);
}

/// The checker itself finds a cycle and reads past comments and strings.
#[test]
fn the_checker_sees_a_cycle_and_ignores_comments_and_strings() {
    let code = code_of(
        "use crate::b::X; // crate::c\n/// crate::d\nlet s = \"crate::e\";\n#[cfg(test)]\nuse crate::f;",
    );
    assert_eq!(crate_references(&code), BTreeSet::from(["b".to_string()]));
    let grouped = code_of("use crate::{g::X, h::{Y, Z}, i};\nlet z = crate::j::f();");
    assert_eq!(
        crate_references(&grouped),
        ["g", "h", "i", "j"].map(String::from).into()
    );
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("a", vec!["b"]),
        ("b", vec!["c"]),
        ("c", vec!["a"]),
        ("d", vec!["a"]),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(cycles(&graph), vec![vec!["a", "b", "c"]]);
    // Paths inside a module: `super::` chains resolve against the file's own module.
    let own = ["import", "gltf", "hierarchy"].map(String::from);
    let code = code_of("use super::super::clip::LocalTrs;\nuse super::{JointNode, x};\nlet y = crate::import::lbs::f();");
    let paths: Vec<String> = module_references(&code, &own)
        .iter()
        .map(|p| p.join("::"))
        .collect();
    assert_eq!(
        paths,
        [
            "import::clip::LocalTrs",
            "import::gltf::JointNode",
            "import::gltf::x",
            "import::lbs::f"
        ]
    );
}
