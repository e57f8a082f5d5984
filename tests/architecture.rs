//! The code's shape, checked: no module of any workspace crate reaches, through
//! `crate::…` or `super::…` paths, a sibling that reaches it back (parents
//! and their children aside), and no file outside `robots/` but the tests
//! names a robot's module. Reads the sources as text; builds nothing.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const CRATES: [&str; 13] = [
    ".",
    "kinematics",
    "plant",
    "camera",
    "estimator",
    "controller",
    "scenario",
    "messages",
    "processes",
    "robots",
    "plot",
    "recording",
    "shaders",
];

type Module = Vec<String>;

/// Every module file of a crate's `src/` (binaries under `bin/` left out).
fn modules(src: &Path) -> BTreeMap<Module, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for path in entries.flatten().map(|e| e.path()) {
            if path.is_dir() {
                if path.file_name().is_some_and(|n| n != "bin") {
                    stack.push(path);
                }
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut m: Module = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
            if m.last().is_some_and(|l| l == "mod") {
                m.pop();
            }
            if m == ["lib"] || m == ["main"] {
                m.clear();
            }
            out.insert(m, path);
        }
    }
    out
}

/// The text without comments and without `#[cfg(test)] mod … { … }` blocks.
fn code(text: &str) -> String {
    let text: String = text.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n");
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        match (after.find("mod "), after.find('{'), after.find(';')) {
            (Some(m), Some(b), semi) if m < b && semi.is_none_or(|s| s > b) => {
                let mut depth = 0;
                let mut end = after.len();
                for (i, c) in after.char_indices().skip(b) {
                    depth += i32::from(c == '{') - i32::from(c == '}');
                    if depth == 0 {
                        end = i + 1;
                        break;
                    }
                }
                rest = &after[end..];
            }
            _ => {
                out.push_str("#[cfg(test)]");
                rest = &after["#[cfg(test)]".len()..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// The paths after `prefix` (`crate::a::b`), as module segments.
fn paths<'a>(text: &'a str, prefix: &'a str) -> impl Iterator<Item = Vec<&'a str>> + 'a {
    text.match_indices(prefix).map(move |(i, _)| {
        let tail = &text[i + prefix.len()..];
        let end = tail.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':')).unwrap_or(tail.len());
        tail[..end].split("::").filter(|s| !s.is_empty()).collect()
    })
}

fn longest_module(mods: &BTreeMap<Module, PathBuf>, path: &[String]) -> Option<Module> {
    (1..=path.len()).rev().map(|n| path[..n].to_vec()).find(|m| mods.contains_key(m))
}

fn cycles_of(dir: &Path) -> Vec<String> {
    let mods = modules(&dir.join("src"));
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, file) in &mods {
        let text = code(&std::fs::read_to_string(file).unwrap());
        let mut targets = Vec::new();
        for p in paths(&text, "crate::") {
            targets.push(p.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        }
        let parent: Vec<String> = m.iter().take(m.len().saturating_sub(1)).cloned().collect();
        for p in paths(&text, "super::") {
            let mut full = parent.clone();
            full.extend(p.iter().map(|s| s.to_string()));
            targets.push(full);
        }
        for t in targets {
            if let Some(t) = longest_module(&mods, &t) {
                // a module's own ancestors (and itself) are no sibling
                if t != *m && !(t.len() < m.len() && m[..t.len()] == t[..]) {
                    edges.entry(m.clone()).or_default().insert(t);
                }
            }
        }
    }
    // depth-first search for a back edge between modules that are not ancestor and descendant
    let mut found = Vec::new();
    let mut state: BTreeMap<Module, u8> = BTreeMap::new();
    fn visit(
        m: &Module,
        edges: &BTreeMap<Module, BTreeSet<Module>>,
        state: &mut BTreeMap<Module, u8>,
        stack: &mut Vec<Module>,
        found: &mut Vec<String>,
    ) {
        state.insert(m.clone(), 1);
        stack.push(m.clone());
        for t in edges.get(m).into_iter().flatten() {
            let ancestor = t.len() < m.len() && m[..t.len()] == t[..];
            if ancestor {
                continue;
            }
            match state.get(t) {
                Some(1) => {
                    let from = stack.iter().position(|x| x == t).unwrap_or(0);
                    let names: Vec<String> = stack[from..].iter().chain([t]).map(|x| x.join("::")).collect();
                    found.push(names.join(" -> "));
                }
                None => visit(t, edges, state, stack, found),
                _ => {}
            }
        }
        stack.pop();
        state.insert(m.clone(), 2);
    }
    for m in mods.keys() {
        if !state.contains_key(m) {
            visit(m, &edges, &mut state, &mut Vec::new(), &mut found);
        }
    }
    found
}

#[test]
fn no_crate_has_a_module_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut all = Vec::new();
    for c in CRATES {
        let dir = root.join(c);
        if dir.join("src").is_dir() {
            all.extend(cycles_of(&dir).into_iter().map(|cycle| format!("{c}: {cycle}")));
        }
    }
    assert!(all.is_empty(), "module cycles:\n{}", all.join("\n"));
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let dir = std::env::temp_dir().join(format!("legservo-arch-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(dir.join("src/lib.rs"), "mod a;\nmod b;\n").unwrap();
    std::fs::write(dir.join("src/a.rs"), "use crate::b::thing;\n").unwrap();
    std::fs::write(dir.join("src/b.rs"), "// crate::a:: in a comment does not count\nuse super::a::other;\n").unwrap();
    let found = cycles_of(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(found[0].contains('a') && found[0].contains('b'), "{found:?}");
}

#[test]
fn processes_and_the_supervisor_name_no_robot() {
    // only the registry (in robots/) lists the robots; the stage binaries and
    // the supervisor get them from it
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut named = Vec::new();
    for dir in ["processes/src", "src"] {
        for (_, file) in modules(&root.join(dir)) {
            let text = code(&std::fs::read_to_string(&file).unwrap()).to_lowercase();
            if ["fivebar", "five_bar", "five-bar", "mepam"].iter().any(|w| text.contains(w)) {
                named.push(file.display().to_string());
            }
        }
        let bins = root.join(dir).join("bin");
        for file in std::fs::read_dir(&bins).into_iter().flatten().flatten().map(|e| e.path()) {
            let text = code(&std::fs::read_to_string(&file).unwrap()).to_lowercase();
            if ["fivebar", "five_bar", "five-bar", "mepam"].iter().any(|w| text.contains(w)) {
                named.push(file.display().to_string());
            }
        }
    }
    assert!(named.is_empty(), "these name a robot: {named:?}");
}
