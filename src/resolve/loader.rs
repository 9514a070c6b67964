//! Loading files: the requested ones, the files they import and the stdlib modules.
//!
//! Imports are followed depth first; a file that is reached again while it is still being
//! loaded closes an import cycle, which is reported at the `use` that closes it.

use super::value::ModuleId;
use crate::diag::{did_you_mean, Diagnostic, SourceMap};
use crate::input::{InputError, InputKind};
use crate::syntax::ast::{self, ItemKind, UseTarget};
use crate::syntax::{parse, FileId, Span};
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

/// The stdlib modules compiled into the binary (used when no stdlib folder is found).
pub(crate) const EMBEDDED_STDLIB: &[(&str, &str)] = &[
    ("effects", include_str!("../../stdlib/effects.dvti")),
    ("pads", include_str!("../../stdlib/pads.dvti")),
    ("rails", include_str!("../../stdlib/rails.dvti")),
    ("sleepers", include_str!("../../stdlib/sleepers.dvti")),
    ("spectra", include_str!("../../stdlib/spectra.dvti")),
    ("thesis", include_str!("../../stdlib/thesis.dvti")),
    ("vehicles", include_str!("../../stdlib/vehicles.dvti")),
];

/// Longest chain of files importing each other (a imports b imports c …).
const MAX_IMPORT_DEPTH: usize = 32;

/// Environment variable naming a stdlib folder to use instead of the built-in one.
pub const STDLIB_ENV: &str = "DVTI_STDLIB";

/// One loaded file.
pub(crate) struct ModuleData {
    pub file: FileId,
    /// `None` when the file could not be read or parsed (already reported).
    pub ast: Option<ast::Module>,
    /// Directory that relative paths in this file are resolved against.
    pub dir: Option<PathBuf>,
    /// Names bound by `use`.
    pub imports: Vec<Import>,
}

/// A name bound by `use`.
pub(crate) struct Import {
    pub name: String,
    pub name_span: Span,
    pub target: ImportTarget,
}

/// What an imported name refers to.
pub(crate) enum ImportTarget {
    /// A whole module (`use stdlib.rails`, `use "base.dvti" as base`).
    Module(ModuleId, String),
    /// One item of a module (`use stdlib.rails.r60e2`).
    Item(ModuleId, String),
    /// The import failed (already reported): uses of the name are silent errors.
    Broken,
}

/// Everything loaded for one check.
pub(crate) struct Loaded {
    pub sources: SourceMap,
    pub modules: Vec<ModuleData>,
    /// The modules of the requested files, in request order (`None`: not loadable).
    pub roots: Vec<Option<ModuleId>>,
    pub diags: Vec<Diagnostic>,
}

/// Where stdlib modules come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stdlib {
    /// `$DVTI_STDLIB` if set, else the crate's `stdlib/` folder if it exists, else the copy
    /// compiled into the binary.
    Auto,
    /// This folder (`<folder>/<module>.dvti`).
    Folder(PathBuf),
    /// The copy compiled into the binary.
    Embedded,
}

enum StdlibDir {
    Disk(PathBuf),
    Embedded,
}

pub(crate) struct Loader {
    out: Loaded,
    by_key: BTreeMap<String, ModuleId>,
    stack: Vec<ModuleId>,
    stdlib: StdlibDir,
}

/// A file given in memory instead of on disk (tests, the formatter).
pub(crate) struct MemoryFile<'a> {
    pub name: &'a str,
    pub text: &'a str,
    pub dir: Option<PathBuf>,
}

impl Loader {
    pub fn new(choice: &Stdlib) -> Loader {
        let stdlib = match choice {
            Stdlib::Folder(d) => StdlibDir::Disk(d.clone()),
            Stdlib::Embedded => StdlibDir::Embedded,
            Stdlib::Auto => match std::env::var_os(STDLIB_ENV) {
                Some(d) => StdlibDir::Disk(PathBuf::from(d)),
                None => {
                    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("stdlib");
                    if d.is_dir() {
                        StdlibDir::Disk(d)
                    } else {
                        StdlibDir::Embedded
                    }
                }
            },
        };
        Loader {
            out: Loaded {
                sources: SourceMap::new(),
                modules: Vec::new(),
                roots: Vec::new(),
                diags: Vec::new(),
            },
            by_key: BTreeMap::new(),
            stack: Vec::new(),
            stdlib,
        }
    }

    pub fn finish(self) -> Loaded {
        self.out
    }

    /// Loads a requested file (and everything it imports).
    pub fn load_root(&mut self, path: &Path) {
        let display = display_path(path);
        let id = self.load_path(path, display, None);
        self.out.roots.push(id);
    }

    /// Loads a requested file given as text.
    pub fn load_memory(&mut self, f: MemoryFile<'_>) {
        let key = format!("memory:{}", f.name);
        let file = self.out.sources.add(f.name, None, f.text);
        let id = self.add_module(key, file, f.text, f.dir);
        self.out.roots.push(Some(id));
    }

    fn load_path(&mut self, path: &Path, display: String, from: Option<Span>) -> Option<ModuleId> {
        let key = std::fs::canonicalize(path)
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or_else(|_| display.clone());
        if let Some(&id) = self.by_key.get(&key) {
            if let Some(pos) = self.stack.iter().position(|&m| m == id) {
                self.report_cycle(pos, id, from);
                return None;
            }
            return Some(id);
        }
        if self.stack.len() >= MAX_IMPORT_DEPTH {
            let mut d = Diagnostic::error(
                "too_deep",
                format!("imports are chained more than {MAX_IMPORT_DEPTH} files deep"),
            );
            if let Some(s) = from {
                d = d.with_label(s, "one import too many");
            }
            self.out.diags.push(d);
            return None;
        }
        let bytes = match crate::input::read(path, InputKind::SCENARIO) {
            Ok(b) => b,
            Err(e) => {
                self.out.diags.push(unreadable(&display, &e, from));
                return None;
            }
        };
        let text = match String::from_utf8(bytes) {
            Ok(t) => t,
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let lossy = String::from_utf8_lossy(e.as_bytes()).into_owned();
                let file = self
                    .out
                    .sources
                    .add(display.clone(), Some(path.into()), &lossy);
                let start = lossy
                    .char_indices()
                    .map(|(i, _)| i)
                    .take_while(|&i| i <= at)
                    .last()
                    .unwrap_or(0);
                self.out.diags.push(
                    Diagnostic::error("not_utf8", format!("`{display}` is not valid UTF-8"))
                        .with_label(Span::new(file, start, start + 1), "this byte")
                        .with_help("save the file as UTF-8"),
                );
                return None;
            }
        };
        let file = self.out.sources.add(display, Some(path.into()), &text);
        let dir = path.parent().map(Path::to_path_buf);
        Some(self.add_module(key, file, &text, dir))
    }

    fn add_module(
        &mut self,
        key: String,
        file: FileId,
        text: &str,
        dir: Option<PathBuf>,
    ) -> ModuleId {
        let ast = match parse(text, file) {
            Ok(m) => Some(m),
            Err(e) => {
                self.out.diags.push((*e).into());
                None
            }
        };
        let id = self.out.modules.len();
        self.out.modules.push(ModuleData {
            file,
            ast,
            dir: dir.clone(),
            imports: Vec::new(),
        });
        self.by_key.insert(key, id);
        self.stack.push(id);
        let uses: Vec<ast::Use> = self.out.modules[id]
            .ast
            .as_ref()
            .map(|m| {
                m.items
                    .iter()
                    .filter_map(|i| match &i.kind {
                        ItemKind::Use(u) => Some(u.clone()),
                        _ => None,
                    })
                    .collect()
            })
            .unwrap_or_default();
        let mut imports = Vec::new();
        for u in &uses {
            if let Some(imp) = self.resolve_use(u, dir.as_deref()) {
                imports.push(imp);
            }
        }
        self.out.modules[id].imports = imports;
        self.stack.pop();
        id
    }

    fn report_cycle(&mut self, pos: usize, id: ModuleId, from: Option<Span>) {
        let names: Vec<String> = self.stack[pos..]
            .iter()
            .chain(std::iter::once(&id))
            .map(|&m| self.module_name(m))
            .collect();
        let chain = names.join(" → ");
        let back_to = self.module_name(id);
        let mut d = Diagnostic::error("import_cycle", format!("import cycle: {chain}"));
        if let Some(s) = from {
            d = d.with_label(s, format!("this import leads back to `{back_to}`"));
        }
        d = d.with_help(
            "files cannot import each other; move what both need into a third file and import that from both",
        );
        self.out.diags.push(d);
    }

    fn module_name(&self, m: ModuleId) -> String {
        self.out
            .modules
            .get(m)
            .and_then(|md| self.out.sources.get(md.file))
            .map_or_else(|| "?".to_string(), |f| f.name.clone())
    }

    fn resolve_use(&mut self, u: &ast::Use, dir: Option<&Path>) -> Option<Import> {
        match &u.target {
            UseTarget::File(s) => {
                let path = match dir {
                    Some(d) => normalize(&d.join(&s.value)),
                    None => normalize(Path::new(&s.value)),
                };
                let (name, name_span) = match &u.alias {
                    Some(a) => (a.name.clone(), a.span),
                    None => {
                        let stem = Path::new(&s.value)
                            .file_stem()
                            .map(|x| x.to_string_lossy().into_owned())
                            .unwrap_or_default();
                        if !is_ident(&stem) {
                            self.out.diags.push(
                                Diagnostic::error(
                                    "import_name",
                                    format!("`{}` needs a name to be imported as", s.value),
                                )
                                .with_label(s.span, "this file name is not a valid name")
                                .with_help(format!("write `use \"{}\" as base`", s.value)),
                            );
                            return None;
                        }
                        (stem, s.span)
                    }
                };
                let display = display_path(&path);
                let target = match self.load_path(&path, display, Some(s.span)) {
                    Some(m) => ImportTarget::Module(m, name.clone()),
                    None => ImportTarget::Broken,
                };
                Some(Import {
                    name,
                    name_span,
                    target,
                })
            }
            UseTarget::Path(p) => {
                let segs = &p.segments;
                let first = segs.first()?;
                if first.name != "stdlib" {
                    self.out.diags.push(
                        Diagnostic::error(
                            "bad_import",
                            format!("`use {}` does not name the stdlib or a file", p.dotted()),
                        )
                        .with_label(p.span, "not an import")
                        .with_help(
                            "import from the stdlib with `use stdlib.rails.r60e2`, or another file with `use \"base.dvti\" as base`",
                        ),
                    );
                    return None;
                }
                let Some(module_seg) = segs.get(1) else {
                    self.out.diags.push(
                        Diagnostic::error("bad_import", "`use stdlib` needs a module name")
                            .with_label(p.span, "which module?")
                            .with_help(format!(
                                "the stdlib modules are {}",
                                stdlib_names().join(", ")
                            )),
                    );
                    return None;
                };
                if segs.len() > 3 {
                    self.out.diags.push(
                        Diagnostic::error("bad_import", "a stdlib import has at most three parts")
                            .with_label(p.span, "too long")
                            .with_help(
                                "write `use stdlib.<module>` or `use stdlib.<module>.<item>`",
                            ),
                    );
                    return None;
                }
                let Some(m) = self.load_stdlib(&module_seg.name, module_seg.span) else {
                    return Some(Import {
                        name: u.alias.as_ref().map_or_else(
                            || segs.last().map_or_else(String::new, |s| s.name.clone()),
                            |a| a.name.clone(),
                        ),
                        name_span: p.span,
                        target: ImportTarget::Broken,
                    });
                };
                let alias = u.alias.as_ref().map(|a| (a.name.clone(), a.span));
                if let Some(item_seg) = segs.get(2) {
                    let target = if self.module_has_item(m, &item_seg.name) {
                        ImportTarget::Item(m, item_seg.name.clone())
                    } else {
                        self.report_missing_item(m, &module_seg.name, item_seg);
                        ImportTarget::Broken
                    };
                    let (name, name_span) = alias.unwrap_or((item_seg.name.clone(), item_seg.span));
                    Some(Import {
                        name,
                        name_span,
                        target,
                    })
                } else {
                    let (name, name_span) =
                        alias.unwrap_or((module_seg.name.clone(), module_seg.span));
                    Some(Import {
                        name,
                        name_span,
                        target: ImportTarget::Module(m, format!("stdlib.{}", module_seg.name)),
                    })
                }
            }
        }
    }

    fn module_has_item(&self, m: ModuleId, name: &str) -> bool {
        match self.out.modules.get(m).and_then(|md| md.ast.as_ref()) {
            Some(a) => item_names(a).iter().any(|n| n == name),
            // Unparsable module: already reported; do not add a second error.
            None => true,
        }
    }

    fn report_missing_item(&mut self, m: ModuleId, module: &str, seg: &ast::Ident) {
        let names = self
            .out
            .modules
            .get(m)
            .and_then(|md| md.ast.as_ref())
            .map(item_names)
            .unwrap_or_default();
        let hint = did_you_mean(&seg.name, names.iter().map(String::as_str));
        let help = match hint {
            Some(h) => format!("did you mean `{h}`?"),
            None => format!("`stdlib.{module}` defines {}", names.join(", ")),
        };
        self.out.diags.push(
            Diagnostic::error(
                "unknown_name",
                format!("`stdlib.{module}` has no `{}`", seg.name),
            )
            .with_label(seg.span, "not defined there")
            .with_help(help),
        );
    }

    fn load_stdlib(&mut self, name: &str, span: Span) -> Option<ModuleId> {
        let display = format!("stdlib/{name}.dvti");
        match &self.stdlib {
            StdlibDir::Disk(d) => {
                let path = d.join(format!("{name}.dvti"));
                if path.is_file() {
                    return self.load_path(&path, display, Some(span));
                }
            }
            StdlibDir::Embedded => {
                if let Some((_, text)) = EMBEDDED_STDLIB.iter().find(|(n, _)| *n == name) {
                    let key = format!("embedded:{name}");
                    if let Some(&id) = self.by_key.get(&key) {
                        if let Some(pos) = self.stack.iter().position(|&m| m == id) {
                            self.report_cycle(pos, id, Some(span));
                            return None;
                        }
                        return Some(id);
                    }
                    let file = self.out.sources.add(display, None, text);
                    return Some(self.add_module(key, file, text, None));
                }
            }
        }
        let names = stdlib_names();
        let help = match did_you_mean(name, names.iter().map(String::as_str)) {
            Some(h) => format!("did you mean `stdlib.{h}`?"),
            None => format!("the stdlib modules are {}", names.join(", ")),
        };
        self.out.diags.push(
            Diagnostic::error(
                "unknown_name",
                format!("there is no stdlib module `{name}`"),
            )
            .with_label(span, "unknown module")
            .with_help(help),
        );
        None
    }
}

/// The diagnostic for a `.dvti` file that could not be read (`from`: the `use` naming it).
fn unreadable(display: &str, e: &InputError, from: Option<Span>) -> Diagnostic {
    let code = match e {
        InputError::NotFound => "file_not_found",
        InputError::NotRegular(_) => "not_a_file",
        InputError::TooLarge { .. } => "file_too_large",
        InputError::Binary(_) => "binary_file",
        InputError::Io(_) => "file_unreadable",
    };
    let kind = InputKind::SCENARIO;
    let mut d = Diagnostic::error(code, format!("`{display}` {}", e.predicate(kind)));
    if let Some(s) = from {
        d = d.with_label(s, "imported here");
    }
    let help = match e {
        InputError::NotFound if from.is_some() => {
            Some("file imports are relative to the importing file".to_string())
        }
        _ => e.help(kind),
    };
    d.with_help_opt(help)
}

/// Names of the stdlib modules.
pub(crate) fn stdlib_names() -> Vec<String> {
    EMBEDDED_STDLIB.iter().map(|(n, _)| n.to_string()).collect()
}

/// Names of a module's `let`s and named blocks.
pub(crate) fn item_names(m: &ast::Module) -> Vec<String> {
    m.items
        .iter()
        .filter_map(|i| match &i.kind {
            ItemKind::Let(l) => Some(l.name.name.clone()),
            ItemKind::Block(b) => b.name.as_ref().map(|n| n.name.clone()),
            ItemKind::Use(_) => None,
        })
        .collect()
}

fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// Removes `.` and `dir/..` pairs without touching the file system.
pub(crate) fn normalize(p: &Path) -> PathBuf {
    let mut out: Vec<Component<'_>> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    if out.is_empty() {
        return PathBuf::from(".");
    }
    out.iter().collect()
}

/// `path` relative to the directory `base`, `/`-separated, the same whatever the working
/// directory (both are given relative to it, or absolute). Lexical when the two share their
/// leading `..`s, else through the absolute paths; `path` as it is without a `base`.
pub(crate) fn relative_to(path: &Path, base: Option<&Path>) -> String {
    let Some(base) = base else {
        return display_path(path);
    };
    let (p, b) = (normalize(path), normalize(base));
    let rel = lexical_relative(&p, &b).or_else(|| {
        let abs = |x: &Path| std::fs::canonicalize(x).or_else(|_| std::path::absolute(x));
        lexical_relative(&abs(&p).ok()?, &abs(&b).ok()?)
    });
    display_path(&rel.unwrap_or(p))
}

/// `path` relative to `base`, both normalised, if that needs no knowledge of the file system.
fn lexical_relative(path: &Path, base: &Path) -> Option<PathBuf> {
    let p: Vec<Component<'_>> = path
        .components()
        .filter(|c| *c != Component::CurDir)
        .collect();
    let b: Vec<Component<'_>> = base
        .components()
        .filter(|c| *c != Component::CurDir)
        .collect();
    if path.is_absolute() != base.is_absolute() {
        return None;
    }
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    // Going up out of a `..` of `base` would need the name of the folder it leads to.
    if b[common..]
        .iter()
        .any(|c| !matches!(c, Component::Normal(_)))
    {
        return None;
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c.as_os_str());
    }
    Some(out)
}

/// A path as shown in diagnostics: normalised, with `/` separators.
pub(crate) fn display_path(p: &Path) -> String {
    normalize(p).to_string_lossy().replace('\\', "/")
}
