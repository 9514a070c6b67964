//! Resolution: files → typed [`ir`](crate::ir) modules plus every diagnostic.
//!
//! Steps: load the requested files and everything they import (stdlib modules and other
//! files, cycles detected), evaluate names, units, `extends` and overrides into untyped
//! values, then type each block against its kind's schema (fields, dimensions, required
//! fields, defaults, physical ranges, referenced data files). Every problem is collected; a
//! declaration with problems is left out of the IR, the others are kept.
//!
//! The stdlib is read from `$DVTI_STDLIB` if set, else from the crate's `stdlib/` folder if it
//! exists, else from the copy compiled into the binary.

mod builtins;
mod eval;
mod loader;
mod typing;
mod value;

pub use loader::{Stdlib, STDLIB_ENV};

/// The kinds of top-level block (`rail`, `track`, `scenario`, …), for editors.
pub fn top_kinds() -> &'static [&'static str] {
    TOP_KINDS
}

/// The stdlib modules compiled into the binary: (module name, text), sorted by name.
pub fn embedded_stdlib() -> &'static [(&'static str, &'static str)] {
    loader::EMBEDDED_STDLIB
}

use crate::diag::{did_you_mean, Diagnostic, SourceMap};
use crate::ir;
use crate::syntax::ast::ItemKind;
use builtins::{builtin, Returns};
use eval::{Evaluator, TOP_KINDS};
use loader::{Loader, MemoryFile};
use std::path::{Path, PathBuf};
use typing::Cx;
use value::{ModuleId, VKind};

/// The result of checking: one IR module per requested file that could be read, the source
/// map for rendering, and all diagnostics (sorted by file and position, duplicates removed).
#[derive(Debug)]
pub struct Checked {
    /// IR of each requested file, in request order (files that could not be read or parsed
    /// are missing; their diagnostics say why).
    pub modules: Vec<ir::Module>,
    /// Every file loaded, including imports and stdlib modules.
    pub sources: SourceMap,
    /// Every problem found; rendering them is up to the caller.
    pub diagnostics: Vec<Diagnostic>,
}

impl Checked {
    /// True if any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }

    /// The first scenario with this name in any checked module.
    pub fn scenario(&self, name: &str) -> Option<&ir::Scenario> {
        self.modules.iter().find_map(|m| m.scenario(name))
    }

    /// The first study with this name in any checked module.
    pub fn study(&self, name: &str) -> Option<&ir::Study> {
        self.modules.iter().find_map(|m| m.study(name))
    }
}

/// Checks files on disk (paths as given; imports and data files are resolved relative to
/// the file that names them).
pub fn check_files<P: AsRef<Path>>(paths: &[P]) -> Checked {
    check_files_with(paths, &Stdlib::Auto)
}

/// [`check_files`] with an explicit stdlib location.
pub fn check_files_with<P: AsRef<Path>>(paths: &[P], stdlib: &Stdlib) -> Checked {
    let mut loader = Loader::new(stdlib);
    for p in paths {
        loader.load_root(p.as_ref());
    }
    finish(loader)
}

/// Checks one file given as text. `name` is shown in diagnostics; `dir` is the directory
/// relative paths are resolved against (`None`: the working directory).
pub fn check_source(name: &str, text: &str, dir: Option<&Path>) -> Checked {
    let mut loader = Loader::new(&Stdlib::Auto);
    loader.load_memory(MemoryFile {
        name,
        text,
        dir: dir.map(PathBuf::from),
    });
    finish(loader)
}

fn finish(loader: Loader) -> Checked {
    let loaded = loader.finish();
    let mut ev = Evaluator::new(&loaded);
    let mut typing_diags = Vec::new();
    let mut modules = Vec::new();
    for root in loaded.roots.iter().flatten() {
        let mut cx_diags = Vec::new();
        let module = resolve_module(&mut ev, *root, &mut cx_diags, &loaded.sources);
        typing_diags.extend(cx_diags);
        if let Some(m) = module {
            modules.push(m);
        }
    }
    let mut diags: Vec<Diagnostic> = loaded.diags.clone();
    diags.extend(std::mem::take(&mut ev.diags));
    diags.extend(typing_diags);
    let mut unique: Vec<Diagnostic> = Vec::new();
    for d in diags {
        if !unique.contains(&d) {
            unique.push(d);
        }
    }
    unique.sort_by_key(|d| {
        d.primary_span()
            .map_or((u32::MAX, 0), |s| (s.file.0, s.start))
    });
    let diagnostics = unique
        .into_iter()
        .map(|d| loaded.sources.finish(d))
        .collect();
    Checked {
        modules,
        sources: loaded.sources,
        diagnostics,
    }
}

/// Types every item of one requested module.
fn resolve_module(
    ev: &mut Evaluator<'_>,
    m: ModuleId,
    diags: &mut Vec<Diagnostic>,
    sources: &SourceMap,
) -> Option<ir::Module> {
    let loaded = ev.loaded;
    let md = loaded.modules.get(m)?;
    let ast = md.ast.as_ref()?;
    let mut out = ir::Module {
        file: sources
            .get(md.file)
            .map(|f| f.name.clone())
            .unwrap_or_default(),
        ..ir::Module::default()
    };
    for item in &ast.items {
        match &item.kind {
            ItemKind::Use(_) => {}
            ItemKind::Let(l) => {
                if !ev.is_registered(m, &l.name.name, item) {
                    ev.check_unregistered(m, item);
                    continue;
                }
                let Some(v) = ev.item(m, &l.name.name, l.name.span) else {
                    continue;
                };
                let mut cx = Cx {
                    diags,
                    root_dir: md.dir.as_deref(),
                };
                if let VKind::Call(c) = &v.kind {
                    match builtin(c.func).map(|b| b.returns) {
                        Some(Returns::Geometry) => {
                            if let Some(g) = typing::geometry(&mut cx, &v, &l.name.name) {
                                out.geometries.push(ir::NamedGeometry {
                                    name: l.name.name.clone(),
                                    geometry: g,
                                });
                            }
                        }
                        Some(Returns::Stiffness) => {
                            let _ = typing::stiffness_source(&mut cx, &v, &l.name.name);
                        }
                        Some(Returns::Calibration) => {
                            let _ = typing::calibration(&mut cx, &v);
                        }
                        Some(Returns::Printed) => {
                            let _ = typing::printed_any(&mut cx, &v, &l.name.name);
                        }
                        _ => {}
                    }
                }
            }
            ItemKind::Block(b) => {
                let Some(name) = &b.name else {
                    ev.check_unregistered(m, item);
                    continue;
                };
                if !TOP_KINDS.contains(&b.kind.name.as_str()) {
                    let help = match did_you_mean(&b.kind.name, TOP_KINDS.iter().copied()) {
                        Some(h) => format!("did you mean `{h}`?"),
                        None => format!("the block kinds are {}", TOP_KINDS.join(", ")),
                    };
                    diags.push(
                        Diagnostic::error(
                            "unknown_kind",
                            format!("unknown block kind `{}`", b.kind.name),
                        )
                        .with_label(b.kind.span, "not a kind of block")
                        .with_help(help),
                    );
                    continue;
                }
                if !ev.is_registered(m, &name.name, item) {
                    ev.check_unregistered(m, item);
                    continue;
                }
                let Some(v) = ev.item(m, &name.name, name.span) else {
                    continue;
                };
                let VKind::Record(rec) = &v.kind else {
                    continue;
                };
                // `candidates = effects` in a loop names a module: its `effect` blocks.
                let library = match rec.field("candidates").map(|f| &f.value) {
                    Some(value::Value {
                        kind: VKind::Namespace(mm, _),
                        span,
                        ..
                    }) if b.kind.name == "loop" => Some(ev.effects_of(*mm, *span)),
                    _ => None,
                };
                let mut cx = Cx {
                    diags,
                    root_dir: md.dir.as_deref(),
                };
                match b.kind.name.as_str() {
                    "rail" => out.rails.extend(typing::rail(&mut cx, rec)),
                    "pad" => out.pads.extend(typing::layer(&mut cx, rec)),
                    "sleeper" => out.sleepers.extend(typing::sleeper(&mut cx, rec)),
                    "track" => out.tracks.extend(typing::track(&mut cx, rec)),
                    "spectrum" => out.spectra.extend(typing::spectrum(&mut cx, rec)),
                    "vehicle" => out.vehicles.extend(typing::vehicle(&mut cx, rec)),
                    "scenario" => out.scenarios.extend(typing::scenario(&mut cx, rec)),
                    "effect" => out.effects.extend(typing::effect(&mut cx, rec)),
                    "loop" => out.loops.extend(typing::closed_loop(&mut cx, rec, library)),
                    "trackside" => out.tracksides.extend(typing::trackside(&mut cx, rec)),
                    _ => out.studies.extend(typing::study(&mut cx, rec)),
                }
            }
        }
    }
    Some(out)
}
