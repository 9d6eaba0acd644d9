//! Tidy checks of the repository itself (as rust-analyzer has them), run by
//! `cargo test --workspace`:
//!
//! - no crate under `crates/` has a cycle between its modules (top-level
//!   modules, and the modules inside each module directory);
//! - ARCHITECTURE.md's code map names every crate and every top-level module;
//! - nothing refers to the project notes kept outside the repository;
//! - only `arap-editor` depends on egui/eframe and only `arap-wasm` on
//!   wasm-bindgen and the browser bindings (ARCHITECTURE.md's invariants).
//!
//! Everything is found by scanning the directories, so new crates and
//! modules are checked without changing this file.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the tests crate is in the repository").to_path_buf()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The crates under `crates/`: directory name and path.
fn crates() -> Vec<(String, PathBuf)> {
    let dir = repo().join("crates");
    let mut out: Vec<(String, PathBuf)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("Cargo.toml").is_file())
        .map(|p| (p.file_name().unwrap_or_default().to_string_lossy().into_owned(), p))
        .collect();
    out.sort();
    out
}

// ---------------------------------------------------------------------------
// A small Rust lexer: enough to find paths, `mod` items and `#[cfg(test)]`.

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    /// `::`
    Path,
    Punct(char),
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    line: usize,
}

fn is_ident_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

fn is_ident_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The tokens of `source` without comments, strings, characters, lifetimes
/// and numbers.
fn lex(source: &str) -> Vec<Token> {
    let c: Vec<char> = source.chars().collect();
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += usize::from(c[i] == '\n');
                    i += 1;
                }
            }
        } else if ch == '"' || (ch == 'b' && at(i + 1) == '"') {
            i += if ch == 'b' { 2 } else { 1 };
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                line += usize::from(at(i) == '\n');
                i += 1;
            }
            i += 1;
        } else if (ch == 'r' || (ch == 'b' && at(i + 1) == 'r')) && {
            let start = if ch == 'b' { i + 2 } else { i + 1 };
            let mut j = start;
            while at(j) == '#' {
                j += 1;
            }
            at(j) == '"'
        } {
            // A raw string: r"...", r#"..."#, br"...".
            let mut j = if ch == 'b' { i + 2 } else { i + 1 };
            let mut hashes = 0;
            while at(j) == '#' {
                hashes += 1;
                j += 1;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (1..=hashes).all(|k| at(j + k) == '#') {
                    j += 1 + hashes;
                    break;
                }
                line += usize::from(c[j] == '\n');
                j += 1;
            }
            i = j;
        } else if ch == '\'' || (ch == 'b' && at(i + 1) == '\'') {
            let q = if ch == 'b' { i + 1 } else { i };
            if at(q + 1) == '\\' {
                // An escaped character literal.
                let mut j = q + 2;
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                i = j + 1;
            } else if at(q + 2) == '\'' {
                i = q + 3;
            } else {
                // A lifetime or a loop label.
                i = q + 1;
                while i < c.len() && is_ident_char(c[i]) {
                    i += 1;
                }
            }
        } else if ch == 'r' && at(i + 1) == '#' && is_ident_start(at(i + 2)) {
            let start = i + 2;
            i = start;
            while i < c.len() && is_ident_char(c[i]) {
                i += 1;
            }
            out.push(Token { tok: Tok::Ident(c[start..i].iter().collect()), line });
        } else if is_ident_start(ch) {
            let start = i;
            while i < c.len() && is_ident_char(c[i]) {
                i += 1;
            }
            out.push(Token { tok: Tok::Ident(c[start..i].iter().collect()), line });
        } else if ch.is_ascii_digit() {
            while i < c.len() && is_ident_char(c[i]) {
                i += 1;
            }
        } else if ch == ':' && at(i + 1) == ':' {
            out.push(Token { tok: Tok::Path, line });
            i += 2;
        } else {
            out.push(Token { tok: Tok::Punct(ch), line });
            i += 1;
        }
    }
    out
}

// ---------------------------------------------------------------------------
// Module paths and the references between them.

/// A reference from code in one file to a module path of the same crate.
#[derive(Debug)]
struct Reference {
    /// The module the code is in (the file's, plus inline modules).
    from: Vec<String>,
    /// The absolute path named (`crate::a::b` is `[a, b]`).
    to: Vec<String>,
    line: usize,
}

/// What one file says about modules.
#[derive(Debug, Default)]
struct FileScan {
    references: Vec<Reference>,
    /// Modules declared only for tests (`#[cfg(test)] mod x;`), as paths.
    test_modules: Vec<Vec<String>>,
    /// The file says `#![cfg(test)]`.
    test_only: bool,
}

fn ident(tokens: &[Token], i: usize) -> Option<&str> {
    match tokens.get(i).map(|t| &t.tok) {
        Some(Tok::Ident(s)) => Some(s),
        _ => None,
    }
}

fn is(tokens: &[Token], i: usize, want: &Tok) -> bool {
    tokens.get(i).is_some_and(|t| &t.tok == want)
}

/// Reads a use tree from `i` (a path, a `{...}` group, `*`): the relative
/// paths it names.
fn use_tree(tokens: &[Token], i: &mut usize) -> Vec<Vec<String>> {
    if is(tokens, *i, &Tok::Punct('{')) {
        *i += 1;
        let mut out = Vec::new();
        while *i < tokens.len() && !is(tokens, *i, &Tok::Punct('}')) {
            let before = *i;
            out.extend(use_tree(tokens, i));
            // Past the comma, or past a token that starts no path.
            if is(tokens, *i, &Tok::Punct(',')) || *i == before {
                *i += 1;
            }
        }
        *i += 1;
        return out;
    }
    if is(tokens, *i, &Tok::Punct('*')) {
        *i += 1;
        return vec![Vec::new()];
    }
    let Some(name) = ident(tokens, *i).map(str::to_string) else { return vec![Vec::new()] };
    *i += 1;
    if is(tokens, *i, &Tok::Path) {
        *i += 1;
        let rest = use_tree(tokens, i);
        if name == "self" {
            return rest;
        }
        return rest
            .into_iter()
            .map(|mut p| {
                p.insert(0, name.clone());
                p
            })
            .collect();
    }
    if ident(tokens, *i) == Some("as") {
        *i += 2;
    }
    if name == "self" { vec![Vec::new()] } else { vec![vec![name]] }
}

/// Skips the item starting at `i` (after its attributes): to its `;` or the
/// end of its `{...}` body.
fn skip_item(tokens: &[Token], mut i: usize) -> usize {
    let mut depth = 0i32;
    while i < tokens.len() {
        match tokens[i].tok {
            Tok::Punct('(' | '[') => depth += 1,
            Tok::Punct(')' | ']') => depth -= 1,
            Tok::Punct(';') if depth == 0 => return i + 1,
            Tok::Punct('{') if depth == 0 => {
                let mut braces = 0;
                while i < tokens.len() {
                    match tokens[i].tok {
                        Tok::Punct('{') => braces += 1,
                        Tok::Punct('}') => {
                            braces -= 1;
                            if braces == 0 {
                                return i + 1;
                            }
                        }
                        _ => {}
                    }
                    i += 1;
                }
            }
            _ => {}
        }
        i += 1;
    }
    i
}

/// The name of a `mod NAME` item starting at `i` (after visibility), if it is one.
fn mod_item(tokens: &[Token], mut i: usize) -> Option<(String, usize)> {
    if ident(tokens, i) == Some("pub") {
        i += 1;
        if is(tokens, i, &Tok::Punct('(')) {
            while i < tokens.len() && !is(tokens, i, &Tok::Punct(')')) {
                i += 1;
            }
            i += 1;
        }
    }
    if ident(tokens, i) != Some("mod") {
        return None;
    }
    ident(tokens, i + 1).map(|name| (name.to_string(), i + 2))
}

/// Whether the attribute tokens (inside `#[...]`) are a `cfg` that holds only in tests.
fn is_test_cfg(attribute: &[Token]) -> bool {
    let names: Vec<&str> =
        attribute.iter().filter_map(|t| if let Tok::Ident(s) = &t.tok { Some(s.as_str()) } else { None }).collect();
    names.first() == Some(&"cfg") && names.contains(&"test") && !names.contains(&"not")
}

fn scan_file(source: &str, module: &[String]) -> FileScan {
    let tokens = lex(source);
    let mut scan = FileScan::default();
    let mut inline: Vec<(String, i32)> = Vec::new();
    let mut depth = 0i32;
    let mut test_next = false;
    let mut i = 0;
    let here = |inline: &[(String, i32)]| -> Vec<String> {
        module.iter().cloned().chain(inline.iter().map(|(m, _)| m.clone())).collect()
    };
    while i < tokens.len() {
        // Attributes: remember a test-only cfg for the item that follows.
        if is(&tokens, i, &Tok::Punct('#')) {
            let inner = is(&tokens, i + 1, &Tok::Punct('!'));
            let open = if inner { i + 2 } else { i + 1 };
            if is(&tokens, open, &Tok::Punct('[')) {
                let mut j = open + 1;
                let mut brackets = 1;
                while j < tokens.len() && brackets > 0 {
                    match tokens[j].tok {
                        Tok::Punct('[') => brackets += 1,
                        Tok::Punct(']') => brackets -= 1,
                        _ => {}
                    }
                    j += 1;
                }
                if is_test_cfg(&tokens[open + 1..j.saturating_sub(1)]) {
                    if inner && depth == 0 && inline.is_empty() {
                        scan.test_only = true;
                        return scan;
                    }
                    test_next = true;
                }
                i = j;
                continue;
            }
        }
        if test_next {
            test_next = false;
            if let Some((name, after)) = mod_item(&tokens, i)
                && is(&tokens, after, &Tok::Punct(';'))
            {
                let mut path = here(&inline);
                path.push(name);
                scan.test_modules.push(path);
            }
            i = skip_item(&tokens, i);
            continue;
        }
        if let Some((name, after)) = mod_item(&tokens, i)
            && is(&tokens, after, &Tok::Punct('{'))
        {
            depth += 1;
            inline.push((name, depth));
            i = after + 1;
            continue;
        }
        match &tokens[i].tok {
            Tok::Punct('{') => depth += 1,
            Tok::Punct('}') => {
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
                depth -= 1;
            }
            Tok::Ident(word) if matches!(word.as_str(), "crate" | "super" | "self") => {
                let after_dollar = i > 0 && is(&tokens, i - 1, &Tok::Punct('$'));
                let after_path = i > 0 && is(&tokens, i - 1, &Tok::Path);
                if !after_dollar && !after_path && is(&tokens, i + 1, &Tok::Path) {
                    let line = tokens[i].line;
                    let from = here(&inline);
                    let mut base = match word.as_str() {
                        "crate" => Vec::new(),
                        "self" => from.clone(),
                        _ => from[..from.len().saturating_sub(1)].to_vec(),
                    };
                    let mut j = i + 2;
                    while ident(&tokens, j) == Some("super") && is(&tokens, j + 1, &Tok::Path) {
                        base.pop();
                        j += 2;
                    }
                    for tail in use_tree(&tokens, &mut j) {
                        let to = base.iter().cloned().chain(tail).collect();
                        scan.references.push(Reference { from: from.clone(), to, line });
                    }
                    i = j;
                    continue;
                }
            }
            _ => {}
        }
        i += 1;
    }
    scan
}

/// One Rust file of a crate's module tree.
struct ModuleFile {
    path: PathBuf,
    module: Vec<String>,
}

/// The files of the module tree of the crate in `dir`: the library's (or,
/// without one, the binary's), with their module paths.
fn module_files(dir: &Path) -> Vec<ModuleFile> {
    let src = dir.join("src");
    let lib = src.join("lib.rs").is_file();
    let mut out = Vec::new();
    let mut stack = vec![src.clone()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for entry in entries.filter_map(Result::ok) {
            let path = entry.path();
            let relative = path.strip_prefix(&src).unwrap_or(&path).to_path_buf();
            let parts: Vec<String> = relative.iter().map(|p| p.to_string_lossy().into_owned()).collect();
            if parts.first().is_some_and(|p| p == "bin") {
                continue;
            }
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let Some(last) = parts.last() else { continue };
            let Some(stem) = last.strip_suffix(".rs") else { continue };
            let mut module: Vec<String> = parts[..parts.len() - 1].to_vec();
            match (parts.len(), stem) {
                (1, "lib") => {}
                (1, "main") if lib => continue,
                (1, "main") => {}
                (_, "mod") => {}
                _ => module.push(stem.to_string()),
            }
            out.push(ModuleFile { path, module });
        }
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    out
}

/// A crate's modules and the references between them, test code left out.
struct CrateModules {
    files: Vec<(ModuleFile, FileScan)>,
    test_modules: BTreeSet<Vec<String>>,
}

impl CrateModules {
    fn new(dir: &Path) -> Self {
        let files: Vec<(ModuleFile, FileScan)> = module_files(dir)
            .into_iter()
            .map(|f| {
                let scan = scan_file(&read(&f.path), &f.module);
                (f, scan)
            })
            .collect();
        let mut test_modules: BTreeSet<Vec<String>> =
            files.iter().flat_map(|(_, scan)| scan.test_modules.iter().cloned()).collect();
        test_modules.extend(files.iter().filter(|(_, s)| s.test_only).map(|(f, _)| f.module.clone()));
        Self { files, test_modules }
    }

    fn is_test_code(&self, module: &[String]) -> bool {
        (1..=module.len()).any(|n| self.test_modules.contains(&module[..n]))
    }

    /// Every module path that has a file, test modules left out.
    fn modules(&self) -> BTreeSet<Vec<String>> {
        self.files.iter().map(|(f, _)| f.module.clone()).filter(|m| !self.is_test_code(m)).collect()
    }
}

/// The graph between the children of `parent`: `from -> to -> [(file, line)]`.
type Graph = BTreeMap<String, BTreeMap<String, Vec<(PathBuf, usize)>>>;

fn graph_below(modules: &CrateModules, parent: &[String]) -> Graph {
    let children: BTreeSet<String> = modules
        .modules()
        .iter()
        .filter(|m| m.len() == parent.len() + 1 && m.starts_with(parent))
        .map(|m| m[parent.len()].clone())
        .collect();
    let mut graph = Graph::new();
    for (file, scan) in &modules.files {
        for r in &scan.references {
            if modules.is_test_code(&r.from) || !r.from.starts_with(parent) || !r.to.starts_with(parent) {
                continue;
            }
            let (Some(a), Some(b)) = (r.from.get(parent.len()), r.to.get(parent.len())) else { continue };
            if a != b && children.contains(a) && children.contains(b) {
                graph.entry(a.clone()).or_default().entry(b.clone()).or_default().push((file.path.clone(), r.line));
            }
        }
    }
    graph
}

/// A cycle of `graph`, if it has one (depth-first search).
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &Graph,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(node.to_string(), 1);
        stack.push(node.to_string());
        for next in graph.get(node).map(|m| m.keys().cloned().collect::<Vec<_>>()).unwrap_or_default() {
            match state.get(&next).copied().unwrap_or(0) {
                1 => {
                    let start = stack.iter().position(|n| *n == next).unwrap_or(0);
                    let mut cycle = stack[start..].to_vec();
                    cycle.push(next);
                    return Some(cycle);
                }
                0 => {
                    if let Some(cycle) = visit(&next, graph, state, stack) {
                        return Some(cycle);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for node in graph.keys() {
        if state.get(node).copied().unwrap_or(0) == 0
            && let Some(cycle) = visit(node, graph, &mut state, &mut Vec::new())
        {
            return Some(cycle);
        }
    }
    None
}

/// Every cycle found in the crate in `dir`, described for a person.
fn module_cycles(name: &str, dir: &Path) -> Vec<String> {
    let modules = CrateModules::new(dir);
    let root = repo();
    let mut parents: BTreeSet<Vec<String>> = BTreeSet::from([Vec::new()]);
    parents.extend(modules.modules().iter().filter(|m| !m.is_empty()).map(|m| m[..m.len() - 1].to_vec()));
    let mut problems = Vec::new();
    for parent in parents {
        let graph = graph_below(&modules, &parent);
        let Some(cycle) = find_cycle(&graph) else { continue };
        let place = if parent.is_empty() { String::new() } else { format!(" (in {})", parent.join("::")) };
        let mut text = format!("{name}{place}: {}", cycle.join(" -> "));
        for pair in cycle.windows(2) {
            if let Some((path, line)) = graph.get(&pair[0]).and_then(|m| m.get(&pair[1])).and_then(|v| v.first()) {
                let shown = path.strip_prefix(&root).unwrap_or(path).display();
                let _ = write!(text, "\n    {} uses {} at {shown}:{line}", pair[0], pair[1]);
            }
        }
        problems.push(text);
    }
    problems
}

#[test]
fn no_crate_has_a_module_cycle() {
    let problems: Vec<String> = crates().iter().flat_map(|(name, dir)| module_cycles(name, dir)).collect();
    assert!(
        problems.is_empty(),
        "module cycles (dependencies between the modules of a crate must run one way: \
         move what both sides need into a module of its own):\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_cycle_check_sees_paths_groups_and_super() {
    let source = "use crate::b::{self, X};\n// crate::c::x in a comment\nfn f() { super::d::g(); let s = \"crate::e::x\"; }\n\
                  #[cfg(test)]\nmod tests { use crate::f::Y; }\n#[cfg(test)]\nmod util;\npub(super) fn h() {}\n\
                  mod inner { use super::super::k::Z; }\n";
    let scan = scan_file(source, &["a".to_string(), "m".to_string()]);
    let refs: Vec<(Vec<&str>, Vec<&str>)> = scan
        .references
        .iter()
        .map(|r| (r.from.iter().map(String::as_str).collect(), r.to.iter().map(String::as_str).collect()))
        .collect();
    assert_eq!(
        refs,
        vec![
            (vec!["a", "m"], vec!["b"]),
            (vec!["a", "m"], vec!["b", "X"]),
            (vec!["a", "m"], vec!["a", "d", "g"]),
            (vec!["a", "m", "inner"], vec!["a", "k", "Z"]),
        ]
    );
    assert_eq!(scan.test_modules, vec![vec!["a".to_string(), "m".to_string(), "util".to_string()]]);
    let mut graph = Graph::new();
    for (a, b) in [("x", "y"), ("y", "z"), ("z", "x"), ("z", "w")] {
        graph.entry(a.into()).or_default().entry(b.into()).or_default().push((PathBuf::new(), 1));
    }
    assert_eq!(find_cycle(&graph), Some(vec!["x".into(), "y".into(), "z".into(), "x".into()]));
    graph.remove("z");
    assert_eq!(find_cycle(&graph), None);
}

// ---------------------------------------------------------------------------
// ARCHITECTURE.md's code map.

/// The text of the code map's entry for each crate: its bullet line and
/// the lines up to the next top-level bullet.
fn code_map_entries() -> BTreeMap<String, String> {
    let text = read(&repo().join("ARCHITECTURE.md"));
    let start = text.find("## Code map").expect("ARCHITECTURE.md has a \"## Code map\" section");
    let section = &text[start..];
    let section = section[3..].find("\n## ").map_or(section, |end| &section[..end + 3]);
    let mut entries = BTreeMap::new();
    let mut current: Option<(String, String)> = None;
    for line in section.lines() {
        if line.starts_with("- ") {
            if let Some((name, body)) = current.take() {
                entries.insert(name, body);
            }
            if let Some(rest) = line.strip_prefix("- `crates/") {
                let name: String = rest.chars().take_while(|c| *c != '`' && *c != '/').collect();
                current = Some((name, String::new()));
            }
        }
        if let Some((_, body)) = &mut current {
            body.push_str(line);
            body.push('\n');
        }
    }
    if let Some((name, body)) = current {
        entries.insert(name, body);
    }
    entries
}

#[test]
fn the_code_map_names_every_crate_and_top_level_module() {
    let entries = code_map_entries();
    let mut missing = Vec::new();
    for (name, dir) in crates() {
        let Some(entry) = entries.get(&name) else {
            missing.push(format!("crates/{name} (a line \"- `crates/{name}`: ...\")"));
            continue;
        };
        for module in CrateModules::new(&dir).modules().iter().filter(|m| m.len() == 1) {
            let m = &module[0];
            if !entry.contains(&format!("`{m}.rs")) && !entry.contains(&format!("`{m}/")) {
                missing.push(format!("crates/{name}: `{m}.rs` (or `{m}/`)"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md's code map lacks (one entry per crate, one mention per top-level module):\n  {}",
        missing.join("\n  ")
    );
}

// ---------------------------------------------------------------------------
// The repository documents itself.

/// The repository's files: those git tracks or would add, else every file
/// outside build outputs and installed packages.
fn repository_files() -> Vec<PathBuf> {
    let root = repo();
    let listed = std::process::Command::new("git")
        .current_dir(&root)
        .args(["ls-files", "-z", "--cached", "--others", "--exclude-standard"])
        .output()
        .ok()
        .filter(|o| o.status.success());
    if let Some(out) = listed {
        return out
            .stdout
            .split(|&b| b == 0)
            .filter(|p| !p.is_empty())
            .map(|p| root.join(String::from_utf8_lossy(p).as_ref()))
            .filter(|p| p.is_file())
            .collect();
    }
    let skip = [".git", "target", "node_modules", "dist", "pkg", "out"];
    let mut files = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().filter_map(Result::ok) {
            let path = entry.path();
            if path.is_dir() {
                if !skip.iter().any(|s| path.file_name().is_some_and(|n| n == *s)) {
                    stack.push(path);
                }
            } else {
                files.push(path);
            }
        }
    }
    files
}

#[test]
fn nothing_refers_to_notes_outside_the_repository() {
    let root = repo();
    let files = repository_files();
    let present: BTreeSet<String> =
        files.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).collect();
    // Built here so that this file does not name them.
    let notes: Vec<String> = ["METHOD", "FORMATS", "TOOLCHAIN"].iter().map(|n| format!("{n}.md")).collect();
    let mut found = Vec::new();
    for path in &files {
        let Ok(text) = std::fs::read_to_string(path) else { continue };
        for (k, line) in text.lines().enumerate() {
            for note in &notes {
                let outside = line.contains(&format!("shared/{note}"));
                let dangling = line.contains(note.as_str()) && !present.contains(note);
                if outside || dangling {
                    let shown = path.strip_prefix(&root).unwrap_or(path).display();
                    found.push(format!("{shown}:{}: {}", k + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "the repository documents itself (docs/): these lines name notes that are not in it:\n  {}",
        found.join("\n  ")
    );
}

// ---------------------------------------------------------------------------
// Dependency invariants.

/// The dependency names of a Cargo.toml, all kinds and targets together.
fn dependency_names(manifest: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    let mut in_dependencies = false;
    for line in manifest.lines().map(str::trim) {
        if let Some(header) = line.strip_prefix('[') {
            let header = header.trim_end_matches(']');
            let last = header.rsplit('.').next().unwrap_or(header);
            in_dependencies = header.ends_with("dependencies");
            if !in_dependencies
                && let Some(table) = header.strip_suffix(&format!(".{last}"))
                && table.ends_with("dependencies")
            {
                // `[dependencies.NAME]`
                names.insert(last.trim_matches('"').to_string());
            }
            continue;
        }
        if in_dependencies && !line.starts_with('#') {
            let key: String = line.chars().take_while(|c| c.is_alphanumeric() || *c == '-' || *c == '_').collect();
            if !key.is_empty() {
                names.insert(key);
            }
        }
    }
    names
}

/// A crate and the dependencies only it may have.
type Owner = (&'static str, fn(&str) -> bool);

#[test]
fn only_the_editor_knows_egui_and_only_the_wasm_crate_wasm_bindgen() {
    let rules: [Owner; 2] = [
        ("arap-editor", |d| d == "eframe" || d == "egui" || d.starts_with("egui_") || d.starts_with("egui-")),
        ("arap-wasm", |d| matches!(d, "wasm-bindgen" | "wasm-bindgen-futures" | "js-sys" | "web-sys")),
    ];
    let mut wrong = Vec::new();
    for (name, dir) in crates() {
        let deps = dependency_names(&read(&dir.join("Cargo.toml")));
        for (owner, belongs) in &rules {
            for dep in deps.iter().filter(|d| belongs(d)) {
                if name != *owner {
                    wrong.push(format!("crates/{name} depends on {dep}, which only {owner} may"));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    let sample = "[dependencies]\na = \"1\"\nb.workspace = true\n[target.'cfg(unix)'.dependencies]\nc = { x = 1 }\n\
                  [dependencies.d]\nversion = \"1\"\n[features]\ne = []\n";
    assert_eq!(dependency_names(sample), ["a", "b", "c", "d"].map(String::from).into_iter().collect());
}
