//! The crate's layering, checked from its source text (issue 26): every top-level module of `src/`
//! imports only modules of lower layers (the paper's stages in order, the shared core at the bottom),
//! so no two modules import each other, and the files of `src/search/` import one another without a
//! cycle. Test code (`#[cfg(test)]` items and `tests.rs` files) may use any stage to set up its
//! fixtures and is not checked.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The layers, bottom first: a module may import the modules of any lower layer, never one of its own
/// layer or a higher one.
const LAYERS: &[&[&str]] = &[
    // Shared by every stage.
    &["core"],
    &["geom"],
    &["combin", "lp"],
    // The paper's stages, in order.
    &["mesh"],
    &["faces"],
    &["orientation"],
    &["screen", "position"],
    &["quality"],
    &["search"],
    &["contacts", "metrics", "verify"],
    &["optimize"],
    // The JSON schema the planner fills.
    &["report"],
    // The planner that chains the stages, and what is built on it.
    &["plan"],
    &["regions", "batch", "render", "mjcf"],
    &["evaluate"],
];

/// The layer of each module.
fn layer_of() -> BTreeMap<&'static str, usize> {
    let mut layers = BTreeMap::new();
    for (i, modules) in LAYERS.iter().enumerate() {
        for m in *modules {
            assert!(layers.insert(*m, i).is_none(), "{m} is in two layers");
        }
    }
    layers
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).expect("a readable src/") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The file's code without its comments and without its test code: each item under `#[cfg(test)]`
/// (a `mod tests { ... }`, a `mod tests;`, a test-only field or function) is left out, up to its
/// closing brace or its end of line.
fn code_of(path: &Path) -> String {
    let text = fs::read_to_string(path).expect("a readable source file");
    let mut code = String::new();
    let mut lines = text.lines().map(|l| match l.find("//") {
        Some(i) => &l[..i],
        None => l,
    });
    while let Some(line) = lines.next() {
        if !line.trim_start().starts_with("#[cfg(test)]") {
            code.push_str(line);
            code.push('\n');
            continue;
        }
        // Skip the item: through its braces if it opens one, else its one line.
        let mut depth = 0i64;
        for item in lines.by_ref() {
            let opened = item.contains('{');
            depth += item.matches('{').count() as i64 - item.matches('}').count() as i64;
            if item.trim_start().starts_with("#[") && !opened {
                continue;
            }
            if depth <= 0 {
                break;
            }
        }
    }
    code
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The identifier at the start of `s`, if any.
fn ident(s: &str) -> Option<&str> {
    let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
    (end > 0).then(|| &s[..end])
}

/// The first path components after every `prefix` in `code` (`prefix` must end in `::`), with the
/// members of a `prefix{a, b::c}` group (its outermost level).
fn paths_after(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(is_ident) {
            continue;
        }
        let tail = rest.trim_start();
        if let Some(group) = tail.strip_prefix('{') {
            let (mut depth, mut item) = (0usize, String::new());
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        found.extend(ident(item.trim()).map(str::to_string));
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                item.push(c);
            }
            found.extend(ident(item.trim()).map(str::to_string));
        } else if let Some(name) = ident(tail) {
            found.insert(name.to_string());
        }
    }
    found
}

/// Each library module's `crate::` imports of other top-level modules, with the files that make them.
/// The binary (`src/bin/`) is its own crate and `lib.rs` only re-exports, so neither is checked.
fn module_imports() -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut imports: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for path in files {
        let rel = path.strip_prefix(&src).expect("a file under src/");
        let first = rel
            .components()
            .next()
            .expect("a path")
            .as_os_str()
            .to_string_lossy()
            .to_string();
        let module = first.strip_suffix(".rs").unwrap_or(&first).to_string();
        if module == "bin" || module == "lib" || path.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let used = imports.entry(module.clone()).or_default();
        for target in paths_after(&code_of(&path), "crate::") {
            if target != module {
                used.entry(target).or_default().insert(rel.display().to_string());
            }
        }
    }
    imports
}

/// A cycle in `graph`, if it has one (as the path that closes it).
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(node) {
            Some(2) => return None,
            Some(1) => {
                let start = path.iter().position(|n| n == node).expect("on the path");
                let mut cycle = path[start..].to_vec();
                cycle.push(node.to_string());
                return Some(cycle);
            }
            _ => {}
        }
        state.insert(node.to_string(), 1);
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, state, path) {
                return Some(c);
            }
        }
        path.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    graph.keys().find_map(|n| visit(n, graph, &mut state, &mut Vec::new()))
}

#[test]
fn every_module_imports_only_lower_layers() {
    let layers = layer_of();
    let imports = module_imports();
    let mut wrong = Vec::new();
    for (module, used) in &imports {
        let Some(&own) = layers.get(module.as_str()) else {
            wrong.push(format!("{module} is in no layer of LAYERS: place it"));
            continue;
        };
        for (target, files) in used {
            match layers.get(target.as_str()) {
                Some(&l) if l < own => {}
                Some(_) => wrong.push(format!("{module} imports {target} (a layer not below it) in {files:?}")),
                // `crate::` paths to items of lib.rs itself (its re-exports) would hide a module.
                None => wrong.push(format!(
                    "{module} imports crate::{target}, which is no module of LAYERS, in {files:?}"
                )),
            }
        }
    }
    assert!(wrong.is_empty(), "layering broken:\n{}", wrong.join("\n"));
    for m in layers.keys() {
        assert!(imports.contains_key(*m), "LAYERS names {m}, which is no module of src/");
    }
}

#[test]
fn no_cycle_between_top_level_modules() {
    let graph = module_imports()
        .into_iter()
        .map(|(m, used)| (m, used.into_keys().collect()))
        .collect();
    assert_eq!(find_cycle(&graph), None, "an import cycle between modules");
}

#[test]
fn no_cycle_between_the_files_of_search() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/search");
    let mut files = Vec::new();
    rust_files(&dir, &mut files);
    let name = |p: &Path| p.file_stem().expect("a file name").to_string_lossy().to_string();
    let children: BTreeSet<String> = files.iter().map(|p| name(p)).filter(|n| n != "mod").collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for path in &files {
        let file = name(path);
        let code = code_of(path);
        let used = graph.entry(file.clone()).or_default();
        if file == "mod" {
            // The parent uses a child by its name (`stream::Stream`, `use filter::Bound`).
            used.extend(
                children
                    .iter()
                    .filter(|c| !paths_after(&format!(" {code}"), &format!("{c}::")).is_empty())
                    .cloned(),
            );
            continue;
        }
        for target in paths_after(&code, "super::")
            .into_iter()
            .chain(paths_after(&code, "crate::search::"))
        {
            if children.contains(&target) {
                used.insert(target);
            } else {
                // An item of the parent itself.
                used.insert("mod".to_string());
            }
        }
        used.remove(&file);
    }
    assert_eq!(
        find_cycle(&graph),
        None,
        "an import cycle between the files of src/search/: {graph:?}"
    );
}
