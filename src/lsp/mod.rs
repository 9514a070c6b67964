//! `dvti lsp`: a language server over stdio (LSP 3.17, on `lsp-server` and `lsp-types`).
//!
//! Diagnostics are those of `dvti check` (resolver, data files, warnings), computed on a
//! worker thread so a slow data file never blocks hover or completion: edits that arrive
//! while one document is being checked replace each other and only the newest text is
//! checked. Saving a file checks the open documents that name it again (imports are read
//! from disk). Hover and completion come from the schema ([`context`]), formatting is
//! `dvti fmt`. A panic while answering is caught and reported to the client's log
//! (`window/logMessage`); the server goes on.

pub mod analysis;
pub mod context;
pub mod navigate;
pub mod text;
pub mod tokens;

use lsp_server::{Connection, Message, Notification, Request, RequestId, Response};
use lsp_types::notification::{
    DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument, DidSaveTextDocument,
    LogMessage, Notification as _, PublishDiagnostics,
};
use lsp_types::request::{
    CodeActionRequest, Completion, DocumentSymbolRequest, Formatting, GotoDefinition, HoverRequest,
    Request as _,
};
use lsp_types::{
    CompletionOptions, CompletionResponse, Hover, HoverContents, HoverProviderCapability,
    LogMessageParams, MarkupContent, MarkupKind, MessageType, OneOf, PublishDiagnosticsParams,
    ServerCapabilities, TextDocumentSyncCapability, TextDocumentSyncKind, TextEdit, Uri,
};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use text::{uri_path, LineIndex};

/// What the server offers.
pub fn capabilities() -> ServerCapabilities {
    ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Kind(TextDocumentSyncKind::FULL)),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![".".into()]),
            ..CompletionOptions::default()
        }),
        document_formatting_provider: Some(OneOf::Left(true)),
        code_action_provider: Some(lsp_types::CodeActionProviderCapability::Simple(true)),
        document_symbol_provider: Some(OneOf::Left(true)),
        definition_provider: Some(OneOf::Left(true)),
        semantic_tokens_provider: Some(
            lsp_types::SemanticTokensServerCapabilities::SemanticTokensOptions(
                lsp_types::SemanticTokensOptions {
                    legend: tokens::legend(),
                    full: Some(lsp_types::SemanticTokensFullOptions::Bool(true)),
                    ..lsp_types::SemanticTokensOptions::default()
                },
            ),
        ),
        ..ServerCapabilities::default()
    }
}

/// Serves on stdin/stdout until the client shuts the server down.
pub fn run_stdio() -> Result<(), String> {
    let (conn, io) = Connection::stdio();
    serve(&conn)?;
    drop(conn);
    io.join().map_err(|e| format!("dvti lsp: {e}"))
}

/// A document to check: its URI, version (echoed in the diagnostics) and newest text.
type Job = (Uri, Option<i32>, String);

/// Runs the protocol on `conn`: initialize, then requests and notifications until shutdown.
pub fn serve(conn: &Connection) -> Result<(), String> {
    let caps = serde_json::to_value(capabilities()).map_err(|e| e.to_string())?;
    conn.initialize(caps)
        .map_err(|e| format!("dvti lsp: {e}"))?;
    let (jobs, queue) = mpsc::channel::<Job>();
    let sender = conn.sender.clone();
    let worker = std::thread::spawn(move || {
        check_worker(&queue, &|m| {
            let _ = sender.send(m);
        })
    });
    let mut docs: Docs = BTreeMap::new();
    for msg in &conn.receiver {
        match msg {
            Message::Request(req) => {
                if conn.handle_shutdown(&req).map_err(|e| e.to_string())? {
                    break;
                }
                let id = req.id.clone();
                let answer = catch_unwind(AssertUnwindSafe(|| answer(&req, &docs)));
                let resp = match answer {
                    Ok(r) => r,
                    Err(_) => {
                        log(
                            conn,
                            &format!("dvti lsp: internal error answering {}", req.method),
                        );
                        Response::new_err(id, -32603, "internal error".into())
                    }
                };
                let _ = conn.sender.send(resp.into());
            }
            Message::Notification(n) => {
                let r = catch_unwind(AssertUnwindSafe(|| notified(n, &mut docs, &jobs)));
                if r.is_err() {
                    log(conn, "dvti lsp: internal error handling a notification");
                }
            }
            Message::Response(_) => {}
        }
    }
    drop(jobs);
    let _ = worker.join();
    Ok(())
}

fn log(conn: &Connection, message: &str) {
    let p = LogMessageParams {
        typ: MessageType::ERROR,
        message: message.to_string(),
    };
    let _ = conn
        .sender
        .send(Notification::new(LogMessage::METHOD.into(), p).into());
}

/// The open documents by URI: URI, version, text.
type Docs = BTreeMap<String, (Uri, Option<i32>, String)>;

/// Keeps the open documents and queues them for checking.
fn notified(n: Notification, docs: &mut Docs, jobs: &mpsc::Sender<Job>) {
    match n.method.as_str() {
        DidOpenTextDocument::METHOD => {
            if let Ok(p) = serde_json::from_value::<lsp_types::DidOpenTextDocumentParams>(n.params)
            {
                let d = p.text_document;
                let v = Some(d.version);
                docs.insert(d.uri.as_str().into(), (d.uri.clone(), v, d.text.clone()));
                let _ = jobs.send((d.uri, v, d.text));
            }
        }
        DidChangeTextDocument::METHOD => {
            if let Ok(p) =
                serde_json::from_value::<lsp_types::DidChangeTextDocumentParams>(n.params)
            {
                // Full sync: the last change holds the whole text.
                if let Some(c) = p.content_changes.into_iter().last() {
                    let uri = p.text_document.uri;
                    let v = Some(p.text_document.version);
                    docs.insert(uri.as_str().into(), (uri.clone(), v, c.text.clone()));
                    let _ = jobs.send((uri, v, c.text));
                }
            }
        }
        DidSaveTextDocument::METHOD => {
            if let Ok(p) = serde_json::from_value::<lsp_types::DidSaveTextDocumentParams>(n.params)
            {
                // Whoever names the saved file reads it from disk: check them again.
                let saved = uri_path(&p.text_document.uri);
                let base = saved
                    .as_ref()
                    .and_then(|s| s.file_name())
                    .map(|b| b.to_string_lossy().into_owned());
                for (uri, v, text) in docs.values() {
                    let imports = base.as_ref().is_some_and(|b| text.contains(b.as_str()));
                    if imports || uri.as_str() == p.text_document.uri.as_str() {
                        let _ = jobs.send((uri.clone(), *v, text.clone()));
                    }
                }
            }
        }
        DidCloseTextDocument::METHOD => {
            if let Ok(p) = serde_json::from_value::<lsp_types::DidCloseTextDocumentParams>(n.params)
            {
                docs.remove(p.text_document.uri.as_str());
                let _ = jobs.send((p.text_document.uri, None, String::new()));
            }
        }
        _ => {}
    }
}

/// Checks queued documents, newest text first wins, and publishes their diagnostics.
fn check_worker(queue: &mpsc::Receiver<Job>, out: &dyn Fn(Message)) {
    while let Ok(first) = queue.recv() {
        let mut pending: BTreeMap<String, Job> = BTreeMap::new();
        pending.insert(first.0.as_str().into(), first);
        while let Ok(more) = queue.try_recv() {
            pending.insert(more.0.as_str().into(), more);
        }
        for (_, (uri, version, text)) in pending {
            let path = uri_path(&uri);
            let diags = catch_unwind(AssertUnwindSafe(|| {
                if text.is_empty() {
                    Vec::new()
                } else {
                    analysis::diagnostics(&uri, path.as_deref(), &text)
                }
            }));
            let diagnostics = match diags {
                Ok(d) => d,
                Err(_) => {
                    let p = LogMessageParams {
                        typ: MessageType::ERROR,
                        message: format!("dvti lsp: internal error checking {}", uri.as_str()),
                    };
                    out(Notification::new(LogMessage::METHOD.into(), p).into());
                    continue;
                }
            };
            let p = PublishDiagnosticsParams {
                uri,
                diagnostics,
                version,
            };
            out(Notification::new(PublishDiagnostics::METHOD.into(), p).into());
        }
    }
}

/// Answers one request from the open documents.
fn answer(req: &Request, docs: &Docs) -> Response {
    let id = req.id.clone();
    let doc = |uri: &Uri| docs.get(uri.as_str()).map(|(_, _, t)| t.as_str());
    match req.method.as_str() {
        HoverRequest::METHOD => {
            let Ok(p) = serde_json::from_value::<lsp_types::HoverParams>(req.params.clone()) else {
                return bad_params(id);
            };
            let pos = p.text_document_position_params;
            let uri = &pos.text_document.uri;
            let hover = doc(uri).and_then(|t| {
                let off = LineIndex::new(t).offset(t, pos.position);
                let schema = context::hover(t, off);
                let resolved = navigate::provenance(uri, t, off);
                match (schema, resolved) {
                    (Some(a), Some(b)) => Some(format!("{a}\n{b}")),
                    (a, b) => a.or(b),
                }
            });
            let h = hover.map(|value| Hover {
                contents: HoverContents::Markup(MarkupContent {
                    kind: MarkupKind::Markdown,
                    value,
                }),
                range: None,
            });
            Response::new_ok(id, h)
        }
        Completion::METHOD => {
            let Ok(p) = serde_json::from_value::<lsp_types::CompletionParams>(req.params.clone())
            else {
                return bad_params(id);
            };
            let pos = p.text_document_position;
            let items = doc(&pos.text_document.uri).map_or_else(Vec::new, |t| {
                let off = LineIndex::new(t).offset(t, pos.position);
                context::completion(t, off)
            });
            Response::new_ok(id, CompletionResponse::Array(items))
        }
        Formatting::METHOD => {
            let Ok(p) =
                serde_json::from_value::<lsp_types::DocumentFormattingParams>(req.params.clone())
            else {
                return bad_params(id);
            };
            let edits = doc(&p.text_document.uri).and_then(|t| {
                let formatted = format(t)?;
                let ix = LineIndex::new(t);
                Some(if formatted == t {
                    Vec::new()
                } else {
                    vec![TextEdit::new(ix.range(t, 0, t.len()), formatted)]
                })
            });
            // A file that does not parse is not formatted (its diagnostics say why).
            Response::new_ok(id, edits)
        }
        CodeActionRequest::METHOD => {
            let Ok(p) = serde_json::from_value::<lsp_types::CodeActionParams>(req.params.clone())
            else {
                return bad_params(id);
            };
            Response::new_ok(id, navigate::code_actions(&p))
        }
        DocumentSymbolRequest::METHOD => {
            let Ok(p) =
                serde_json::from_value::<lsp_types::DocumentSymbolParams>(req.params.clone())
            else {
                return bad_params(id);
            };
            let symbols = doc(&p.text_document.uri).map(navigate::symbols);
            Response::new_ok(id, symbols.map(lsp_types::DocumentSymbolResponse::Nested))
        }
        GotoDefinition::METHOD => {
            let Ok(p) =
                serde_json::from_value::<lsp_types::GotoDefinitionParams>(req.params.clone())
            else {
                return bad_params(id);
            };
            let pos = p.text_document_position_params;
            let uri = pos.text_document.uri;
            let found = doc(&uri).and_then(|t| {
                let off = LineIndex::new(t).offset(t, pos.position);
                navigate::definition(&uri, t, off)
            });
            Response::new_ok(id, found.map(lsp_types::GotoDefinitionResponse::Scalar))
        }
        lsp_types::request::SemanticTokensFullRequest::METHOD => {
            let Ok(p) =
                serde_json::from_value::<lsp_types::SemanticTokensParams>(req.params.clone())
            else {
                return bad_params(id);
            };
            let data = doc(&p.text_document.uri).map(|t| {
                lsp_types::SemanticTokensResult::Tokens(lsp_types::SemanticTokens {
                    result_id: None,
                    data: tokens::tokens(t),
                })
            });
            Response::new_ok(id, data)
        }
        _ => Response::new_err(id, -32601, format!("{} is not supported", req.method)),
    }
}

/// The canonical text of a document (`dvti fmt`), if it parses.
fn format(t: &str) -> Option<String> {
    let mut sources = crate::diag::SourceMap::new();
    let id = sources.add("document", None, t);
    let m = crate::syntax::parse(t, id).ok()?;
    Some(crate::syntax::fmt::format_module(&m))
}

fn bad_params(id: RequestId) -> Response {
    Response::new_err(id, -32602, "invalid params".into())
}
