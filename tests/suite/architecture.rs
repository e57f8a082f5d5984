//! The code's shape, checked: no module of any workspace crate reaches, through
//! `crate::…` or `super::…` paths, a sibling that reaches it back (parents
//! and their children aside), no file outside `robots/` but the tests
//! names a robot's module, and no robot's module (its tests included) reaches
//! another robot's. Reads the sources as text; builds nothing.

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

/// Every robot of the registry by the words code would name it with: its
/// `robot` key and its title, lower case (`fivebar`, `five-bar`, `gough`,
/// `gough–stewart platform`, …).
fn robot_words() -> Vec<String> {
    use robots::Robot;
    let mut words = Vec::new();
    for kind in robots::registry::Kind::ALL {
        robots::with_robot!(kind, R => words.extend([R::NAME.to_lowercase(), R::TITLE.to_lowercase()]));
    }
    words.sort();
    words.dedup();
    words
}

/// Whether `text` has `word` as a whole word (not inside an identifier
/// such as `delta_ns`).
fn names_word(text: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    text.match_indices(word).any(|(i, _)| {
        !text[..i].chars().next_back().is_some_and(ident) && !text[i + word.len()..].chars().next().is_some_and(ident)
    })
}

#[test]
fn processes_and_the_supervisor_name_no_robot() {
    // only the registry (in robots/) lists the robots; the stage binaries and
    // the supervisor get them from it
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let words = robot_words();
    assert!(robots::registry::Kind::ALL.iter().all(|k| words.contains(&k.name().to_string())), "{words:?}");
    let names_a_robot = |file: &Path| {
        let text = code(&std::fs::read_to_string(file).unwrap()).to_lowercase();
        words.iter().any(|w| names_word(&text, w))
    };
    let mut named = Vec::new();
    for dir in ["processes/src", "src"] {
        for (_, file) in modules(&root.join(dir)) {
            if names_a_robot(&file) {
                named.push(file.display().to_string());
            }
        }
        let bins = root.join(dir).join("bin");
        for file in std::fs::read_dir(&bins).into_iter().flatten().flatten().map(|e| e.path()) {
            if names_a_robot(&file) {
                named.push(file.display().to_string());
            }
        }
    }
    assert!(named.is_empty(), "these name a robot: {named:?}");
}

#[test]
fn a_robot_named_as_a_word_is_caught_and_an_identifier_is_not() {
    let words = robot_words();
    let named = |text: &str| {
        let text = code(text).to_lowercase();
        words.iter().any(|w| names_word(&text, w))
    };
    for planted in ["use robots::delta::Delta;", "let p = gough::model::Pose::default();", "type R = Mepam;"] {
        assert!(named(planted), "{planted}");
    }
    // inside an identifier or a line comment it names nothing
    for clean in ["self.next_ns.saturating_add_signed(delta_ns)", "let fivebars = 2;", "// the five-bar"] {
        assert!(!named(clean), "{clean}");
    }
}

/// `text` with its comments and the insides of its string and character
/// literals turned to spaces (line breaks kept), so that offsets and line
/// numbers still point into the file.
fn blank(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let hide = |out: &mut Vec<u8>, from: usize, to: usize| {
        out[from..to.min(b.len())].iter_mut().filter(|c| **c != b'\n').for_each(|c| *c = b' ');
    };
    let word_start = |i: usize| i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            let end = b[i..].iter().position(|&c| c == b'\n').map_or(b.len(), |n| i + n);
            hide(&mut out, i, end);
            i = end;
        } else if b[i..].starts_with(b"/*") {
            // block comments nest
            let (mut depth, mut j) = (0, i);
            while j < b.len() {
                if b[j..].starts_with(b"/*") {
                    depth += 1;
                    j += 2;
                } else if b[j..].starts_with(b"*/") {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            hide(&mut out, i, j);
            i = j;
        } else if b[i] == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            hide(&mut out, i + 1, j);
            i = j + 1;
        } else if b[i] == b'r' && (word_start(i) || (matches!(b[i - 1], b'b' | b'c') && word_start(i - 1))) {
            // a raw string `r"…"`, `r#"…"#`, … (and `r#ident`, which is none)
            let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
            let open = i + 1 + hashes;
            if b.get(open) != Some(&b'"') {
                i += 1;
                continue;
            }
            let close: Vec<u8> = std::iter::once(b'"').chain(std::iter::repeat_n(b'#', hashes)).collect();
            let end = b[open + 1..].windows(close.len()).position(|w| w == close).map_or(b.len(), |n| open + 1 + n);
            hide(&mut out, open + 1, end);
            i = end + close.len();
        } else if b[i] == b'\'' {
            // a character literal, or else a lifetime or a label
            let next = text[i + 1..].chars().next().map_or(0, char::len_utf8);
            let end = if b.get(i + 1) == Some(&b'\\') {
                b.get(i + 3..).and_then(|r| r.iter().position(|&c| c == b'\'')).map(|n| i + 3 + n)
            } else {
                (b.get(i + 1 + next) == Some(&b'\'')).then_some(i + 1 + next)
            };
            match end {
                Some(end) => {
                    hide(&mut out, i + 1, end);
                    i = end + 1;
                }
                None => i += 1,
            }
        } else {
            i += 1;
        }
    }
    String::from_utf8(out).expect("only whole characters are blanked")
}

type Token<'a> = (usize, &'a str);

/// The tokens of blanked text, with their offsets: identifiers (keywords
/// among them), `::`, and every other character on its own.
fn tokens(text: &str) -> Vec<Token<'_>> {
    let mut out = Vec::new();
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if c.is_whitespace() {
            continue;
        }
        let mut end = i + c.len_utf8();
        if c.is_alphanumeric() || c == '_' {
            while let Some((j, d)) = chars.next_if(|&(_, d)| d.is_alphanumeric() || d == '_') {
                end = j + d.len_utf8();
            }
        } else if c == ':' && chars.next_if(|&(_, d)| d == ':').is_some() {
            end += 1;
        }
        out.push((i, &text[i..end]));
    }
    out
}

fn is_ident(token: &str) -> bool {
    token.starts_with(|c: char| c.is_alphabetic() || c == '_')
}

/// Every path of the path or use tree that starts at `toks[i]`, each as its
/// segments (`prefix` first), and the index past the tree:
/// `crate::{a::b, c}` gives `crate::a::b` and `crate::c`.
fn use_tree<'a>(toks: &[Token<'a>], mut i: usize, mut prefix: Vec<Token<'a>>) -> (Vec<Vec<Token<'a>>>, usize) {
    while let Some(&t) = toks.get(i).filter(|t| is_ident(t.1)) {
        prefix.push(t);
        i += 1;
        if toks.get(i).is_none_or(|t| t.1 != "::") {
            break;
        }
        i += 1;
        if toks.get(i).is_some_and(|t| t.1 == "{") {
            let mut all = Vec::new();
            i += 1;
            while toks.get(i).is_some_and(|t| t.1 != "}") {
                let (paths, next) = use_tree(toks, i, prefix.clone());
                all.extend(paths);
                // on to the next item, past a rename (`as x`) or a glob
                let mut depth = 0;
                i = next;
                while let Some(t) = toks.get(i) {
                    match t.1 {
                        "}" if depth == 0 => break,
                        "," if depth == 0 => {
                            i += 1;
                            break;
                        }
                        "{" => depth += 1,
                        "}" => depth -= 1,
                        _ => {}
                    }
                    i += 1;
                }
            }
            return (all, i + 1);
        }
    }
    (vec![prefix], i)
}

/// The module path from the crate root that `segs`, written in module `at`,
/// names; `None` where `super` climbs above the root.
fn resolve(segs: &[&str], at: &[String]) -> Option<Module> {
    let mut out = if matches!(segs.first()?, &"crate" | &"robots") { Vec::new() } else { at.to_vec() };
    let skip = usize::from(segs[0] != "super");
    for s in &segs[skip..] {
        match *s {
            "super" => {
                out.pop()?;
            }
            "self" => {}
            s => out.push(s.to_string()),
        }
    }
    Some(out)
}

/// A path of a file: the line it names its first module on, what it names
/// (from the crate root) and how it is written.
struct Reach {
    line: usize,
    module: Module,
    written: String,
}

/// Every path in `text`, the file of module `at`, that starts at `crate`
/// (`$crate`), `robots`, `self` or `super`, in `use` or anywhere else, with
/// `super` counted from the inline module (`mod tests { … }`) it is written in.
fn module_paths(text: &str, at: &[String]) -> Vec<Reach> {
    let text = blank(text);
    let breaks: Vec<usize> = text.match_indices('\n').map(|(i, _)| i).collect();
    let toks = tokens(&text);
    let starts = ["crate", "robots", "self", "super"];
    let mut inline: Vec<(String, usize)> = Vec::new(); // each with the brace depth inside it
    let mut depth = 0;
    let mut read_to = 0; // tokens before this belong to a path already read
    let mut out = Vec::new();
    for i in 0..toks.len() {
        match toks[i].1 {
            "{" => {
                depth += 1;
                if i >= 2 && toks[i - 2].1 == "mod" && is_ident(toks[i - 1].1) {
                    inline.push((toks[i - 1].1.to_string(), depth));
                }
            }
            "}" => {
                if inline.last().is_some_and(|m| m.1 == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
            }
            _ => {}
        }
        let path_start = i >= read_to
            && starts.contains(&toks[i].1)
            && toks.get(i + 1).is_some_and(|t| t.1 == "::")
            && !(i >= 2 && toks[i - 1].1 == "::" && (is_ident(toks[i - 2].1) || toks[i - 2].1 == ">"));
        if !path_start {
            continue;
        }
        let (trees, next) = use_tree(&toks, i, Vec::new());
        read_to = next;
        let dollar = if i > 0 && toks[i - 1].1 == "$" { "$" } else { "" };
        let mut here = at.to_vec();
        here.extend(inline.iter().map(|m| m.0.clone()));
        for segs in trees {
            let names: Vec<&str> = segs.iter().map(|s| s.1).collect();
            let Some(module) = resolve(&names, &here) else { continue };
            let named = segs.iter().find(|s| !starts.contains(&s.1)).unwrap_or(&segs[0]);
            out.push(Reach {
                line: breaks.partition_point(|&b| b < named.0) + 1,
                module,
                written: format!("{dollar}{}", names.join("::")),
            });
        }
    }
    out
}

/// The paths in `text`, the file of module `at` (of the robot `at[0]`),
/// that reach the module of another of `robots`: `(line, other, path)`.
fn robot_reaches(text: &str, at: &[String], robots: &BTreeSet<String>) -> Vec<(usize, String, String)> {
    module_paths(text, at)
        .into_iter()
        .filter_map(|r| {
            let other = r.module.into_iter().next()?;
            (robots.contains(&other) && at.first() != Some(&other)).then_some((r.line, other, r.written))
        })
        .collect()
}

/// The robots: every directory `robots/src/<name>/` that is a module, one
/// with a `mod.rs` or beside a `<name>.rs`.
fn robot_names(src: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for path in std::fs::read_dir(src).into_iter().flatten().flatten().map(|e| e.path()) {
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else { continue };
        if path.is_dir() && (path.join("mod.rs").is_file() || src.join(format!("{name}.rs")).is_file()) {
            out.insert(name.to_string());
        }
    }
    out
}

/// Every `.rs` file under `dir`, sorted.
fn rs_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for path in std::fs::read_dir(&dir).into_iter().flatten().flatten().map(|e| e.path()) {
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

/// The module of a file, from its path relative to the crate's `src/`.
fn module_of(rel: &Path) -> Module {
    let mut m: Module = rel.with_extension("").iter().map(|p| p.to_string_lossy().into_owned()).collect();
    if m.last().is_some_and(|l| l == "mod") {
        m.pop();
    }
    m
}

#[test]
fn no_robot_module_reaches_another() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = root.join("robots/src");
    let robots = robot_names(&src);
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    let mut problems = Vec::new();
    // the discovery checked against the crate root and the registry
    let lib = blank(&read(&src.join("lib.rs")));
    let declared = tokens(&lib);
    let registered: BTreeSet<String> = module_paths(&read(&src.join("registry.rs")), &["registry".to_string()])
        .into_iter()
        .filter_map(|r| r.module.into_iter().next())
        .collect();
    let mut scanned = Vec::new();
    for robot in &robots {
        if !declared.windows(3).any(|w| w[0].1 == "mod" && w[1].1 == robot && w[2].1 == ";") {
            problems.push(format!("robots/src/{robot}/: robots/src/lib.rs declares no `mod {robot};`"));
        }
        if !registered.contains(robot) {
            problems.push(format!("robots/src/{robot}/: robots/src/registry.rs does not register it"));
        }
        let mut files = rs_files(&src.join(robot));
        files.extend(Some(src.join(format!("{robot}.rs"))).filter(|f| f.is_file()));
        for file in &files {
            let at = module_of(file.strip_prefix(&src).unwrap());
            for (line, other, path) in robot_reaches(&read(file), &at, &robots) {
                let file = file.strip_prefix(root).unwrap().display();
                problems.push(format!("{file}:{line}: {robot} reaches {other} (`{path}`)"));
            }
        }
        scanned.push(format!("{robot} ({} files)", files.len()));
    }
    let scanned = scanned.join(", ");
    println!("robots scanned: {scanned}");
    for kind in robots::registry::Kind::ALL {
        let today = kind.name();
        assert!(robots.contains(today), "{today} is not among the robots found: {scanned}");
    }
    assert!(problems.is_empty(), "robots scanned: {scanned}\n{}", problems.join("\n"));
}

#[test]
fn the_robot_rule_catches_a_planted_import() {
    let robots: BTreeSet<String> = ["fivebar", "mepam", "delta"].map(String::from).into();
    let caught = |text: &str, module: &str| {
        let at: Module = module.split("::").map(String::from).collect();
        robot_reaches(text, &at, &robots).into_iter().map(|(l, o, p)| format!("{l}: {o} {p}")).collect::<Vec<_>>()
    };
    // caught
    let text = "use crate::fivebar::model::FiveBar;\n";
    assert_eq!(caught(text, "mepam::wire"), ["1: fivebar crate::fivebar::model::FiveBar"]);
    let text = "fn name() -> &'static str {\n    let c = '\"';\n    crate::delta::Delta::NAME\n}\n";
    assert_eq!(caught(text, "mepam::robot"), ["3: delta crate::delta::Delta::NAME"]);
    // from `mepam/model/fk.rs` (module `mepam::model::fk`) the root is three
    // `super`s up; from `mepam/model/mod.rs` (module `mepam::model`), two
    let text = "use super::super::super::fivebar::x;\n";
    assert_eq!(caught(text, "mepam::model::fk"), ["1: fivebar super::super::super::fivebar::x"]);
    assert_eq!(caught("use super::super::fivebar::x;\n", "mepam::model"), ["1: fivebar super::super::fivebar::x"]);
    let text = "use crate::{\n    stage::Lines,\n    delta::{self, Delta as D},\n};\n";
    assert_eq!(caught(text, "mepam"), ["3: delta crate::delta::self", "3: delta crate::delta::Delta"]);
    let text = "let r = robots::fivebar::Fivebar::NAME;";
    assert_eq!(caught(text, "delta::sim"), ["1: fivebar robots::fivebar::Fivebar::NAME"]);
    assert_eq!(caught("macro_rules! m { () => { $crate::delta::X } }", "fivebar"), ["1: delta $crate::delta::X"]);
    // `super` counts from the inline module it is written in, and test files count
    let text = "#[cfg(test)]\nmod tests {\n    use super::super::delta::Delta;\n}\n";
    assert_eq!(caught(text, "mepam"), ["3: delta super::super::delta::Delta"]);
    let text = "#[cfg(test)]\nmod tests {\n    use super::super::super::fivebar::wire;\n}\n";
    assert_eq!(caught(text, "mepam::wire"), ["3: fivebar super::super::super::fivebar::wire"]);
    let text = "use super::super::super::delta::model::Delta;\n";
    assert_eq!(caught(text, "mepam::model::tests_fk"), ["1: delta super::super::super::delta::model::Delta"]);
    // not caught: shared modules, the robot's own modules, comments, literals
    assert!(caught("use crate::stage::Lines;\n", "mepam::wire").is_empty());
    assert!(caught("use super::model::Pose;\n", "mepam::robot").is_empty());
    assert!(caught("use crate::mepam::model::Mepam;\nuse super::super::Delta;\n", "mepam::model::fk").is_empty());
    // two `super`s up from `mepam::model::fk` is `mepam`: this names `mepam::fivebar`
    assert!(caught("use super::super::fivebar::x;\n", "mepam::model::fk").is_empty());
    let text = "#[cfg(test)]\nmod tests {\n    use super::super::fivebar::x;\n}\n";
    assert!(caught(text, "mepam::wire").is_empty(), "that is mepam::fivebar");
    let text = "// crate::fivebar::x\n/// [`crate::delta::Delta`]\n//! robots::fivebar\n/* crate::delta /* nested */ crate::fivebar */\n";
    assert!(caught(text, "mepam::wire").is_empty());
    let text = "let s = \"crate::fivebar::x\";\nlet r = r#\"super::super::delta\"#;\npub(crate) fn f() {}\n";
    assert!(caught(text, "mepam::wire").is_empty());
}
