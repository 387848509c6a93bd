//! The library's import graph: one node per top-level module of `src/` (a file or a folder),
//! an edge A → B for every `crate::B` that A's code names (comments and test files left out).
//! Data flows one way, so the graph has no cycle, and no module reaches into the CLI.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The `.rs` files of a module (a folder's, recursively), test files (`tests.rs`) left out.
fn files(p: &Path, out: &mut Vec<PathBuf>) {
    if p.is_dir() {
        let mut es: Vec<_> = std::fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        es.sort();
        for e in es {
            files(&e, out);
        }
    } else if p.extension().is_some_and(|x| x == "rs") && p.file_name().unwrap() != "tests.rs" {
        out.push(p.to_path_buf());
    }
}

/// The modules each module names (`crate::x`), outside comments and `#[cfg(test)]` tails.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut mods: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if name == "main" || name == "lib" {
            continue;
        }
        files(&p, mods.entry(name).or_default());
    }
    let mut g = BTreeMap::new();
    for (m, fs) in &mods {
        let mut to = BTreeSet::new();
        for f in fs {
            let text = std::fs::read_to_string(f).unwrap();
            let code = text.split("#[cfg(test)]").next().unwrap();
            for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
                for (i, _) in line.match_indices("crate::") {
                    let rest = &line[i + 7..];
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                        .collect();
                    if &name != m && mods.contains_key(&name) {
                        to.insert(name);
                    }
                }
            }
        }
        g.insert(m.clone(), to);
    }
    g
}

/// A cycle of the graph, if it has one (depth-first search, colours).
fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        v: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        path.push(v.to_string());
        for w in &g[v] {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = path.iter().position(|x| x == w).unwrap();
                    let mut c = path[at..].to_vec();
                    c.push(w.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(w, g, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in g.keys() {
        if state.get(v.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(v, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn the_librarys_import_graph_has_no_cycle_and_no_module_reaches_into_the_cli() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let g = graph(&src);
    assert!(g.len() > 20, "{} modules", g.len());
    // The graph is read: the report names the solver, the DEM the scene.
    assert!(g["report"].contains("solve"), "{:?}", g["report"]);
    assert!(g["dem"].contains("scene"), "{:?}", g["dem"]);
    if let Some(c) = cycle(&g) {
        panic!("an import cycle: {}", c.join(" → "));
    }
    for (m, to) in &g {
        assert!(
            m == "cli" || !to.contains("cli"),
            "{m} reaches into the CLI"
        );
    }
    // A planted edge back closes a cycle, and the search finds it.
    let mut planted = g.clone();
    planted.get_mut("scene").unwrap().insert("report".into());
    assert!(cycle(&planted).is_some());
}
