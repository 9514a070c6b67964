//! `dvti lsp` through the protocol: a client that speaks JSON-RPC to the built server over
//! pipes (framing by `lsp-server`'s `Message`), as an editor does.

use lsp_server::{Message, Notification, Request, RequestId};
use serde_json::{json, Value};
use std::io::{BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// A client of one server process.
pub struct Client {
    child: Child,
    stdin: ChildStdin,
    incoming: mpsc::Receiver<Message>,
    next: i32,
    /// Notifications received while waiting for something else.
    pub seen: Vec<Notification>,
}

impl Client {
    /// Starts `dvti lsp` and initializes it.
    pub fn start() -> Client {
        let mut child = Command::new(env!("CARGO_BIN_EXE_dvti"))
            .arg("lsp")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start dvti lsp");
        let stdin = child.stdin.take().unwrap();
        let stdout = child.stdout.take().unwrap();
        let (tx, incoming) = mpsc::channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(stdout);
            while let Ok(Some(m)) = Message::read(&mut r) {
                if tx.send(m).is_err() {
                    break;
                }
            }
        });
        let mut c = Client {
            child,
            stdin,
            incoming,
            next: 1,
            seen: Vec::new(),
        };
        let caps = c.request(
            "initialize",
            json!({"processId": null, "rootUri": null, "capabilities": {}}),
        );
        assert_eq!(caps["capabilities"]["hoverProvider"], json!(true), "{caps}");
        c.notify("initialized", json!({}));
        c
    }

    fn send(&mut self, m: Message) {
        m.write(&mut self.stdin).expect("write to the server");
        self.stdin.flush().unwrap();
    }

    /// Sends a request and waits for its response's result.
    pub fn request(&mut self, method: &str, params: Value) -> Value {
        let id = self.next;
        self.next += 1;
        self.send(Request::new(RequestId::from(id), method.into(), params).into());
        loop {
            match self.recv() {
                Message::Response(r) if r.id == RequestId::from(id) => {
                    return match r.response_result {
                        Ok(v) => v,
                        Err(e) => panic!("{method}: {e:?}"),
                    };
                }
                Message::Notification(n) => self.seen.push(n),
                _ => {}
            }
        }
    }

    /// Sends a notification.
    pub fn notify(&mut self, method: &str, params: Value) {
        self.send(Notification::new(method.into(), params).into());
    }

    fn recv(&mut self) -> Message {
        self.incoming
            .recv_timeout(Duration::from_secs(60))
            .expect("the server answers within 60 s")
    }

    /// Waits for the diagnostics published for version `version` of `uri`.
    pub fn diagnostics(&mut self, uri: &str, version: i32) -> Vec<Value> {
        let is = |n: &Notification| is_diags_for(n, uri) && n.params["version"] == json!(version);
        if let Some(i) = self.seen.iter().position(is) {
            let n = self.seen.remove(i);
            return n.params["diagnostics"].as_array().cloned().unwrap();
        }
        loop {
            if let Message::Notification(n) = self.recv() {
                if is(&n) {
                    return n.params["diagnostics"].as_array().cloned().unwrap();
                }
                self.seen.push(n);
            }
        }
    }

    /// Shuts the server down; it exits with success.
    pub fn shutdown(mut self) {
        self.request("shutdown", Value::Null);
        self.notify("exit", Value::Null);
        let status = self.child.wait().unwrap();
        assert!(status.success(), "{status}");
    }
}

fn is_diags_for(n: &Notification, uri: &str) -> bool {
    n.method == "textDocument/publishDiagnostics" && n.params["uri"] == json!(uri)
}

/// `file://` URI of a path.
pub fn uri(p: &Path) -> String {
    format!("file://{}", p.display())
}

fn open(c: &mut Client, uri: &str, text: &str) {
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "dvti", "version": 1, "text": text}}),
    );
}

fn change(c: &mut Client, uri: &str, version: i32, text: &str) {
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": version}, "contentChanges": [{"text": text}]}),
    );
}

fn at(uri: &str, text: &str, needle: &str, extra: usize) -> Value {
    let off = text.find(needle).unwrap() + extra;
    let line = text[..off].matches('\n').count();
    let col = off - text[..off].rfind('\n').map_or(0, |i| i + 1);
    json!({"textDocument": {"uri": uri}, "position": {"line": line, "character": col}})
}

/// One line per diagnostic: severity, code, range, message (for snapshots).
fn summary(diags: &[Value]) -> String {
    diags
        .iter()
        .map(|d| {
            let r = &d["range"];
            format!(
                "{} {} {}:{}-{}:{} {}",
                d["severity"],
                d["code"].as_str().unwrap_or(""),
                r["start"]["line"],
                r["start"]["character"],
                r["end"]["line"],
                r["end"]["character"],
                d["message"].as_str().unwrap_or("")
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

const TABLE1: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/table1_zimmermann.dvti"
);

#[test]
fn diagnostics_hover_completion_and_formatting_over_the_protocol() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t1.dvti");
    let good = std::fs::read_to_string(TABLE1).unwrap();
    let bad = good.replace("spacing = 600 mm", "spacng = 600 mm");
    std::fs::write(&path, &bad).unwrap();
    let u = uri(&path);
    let mut c = Client::start();
    open(&mut c, &u, &bad);
    let diags = c.diagnostics(&u, 1);
    insta::assert_snapshot!("lsp_unknown_field", summary(&diags));
    // The edit that fixes it clears the diagnostics.
    change(&mut c, &u, 2, &good);
    assert_eq!(c.diagnostics(&u, 2), Vec::<Value>::new());
    // Hover: a field of the enclosing block, from the schema; a quantity's SI value.
    let h = c.request("textDocument/hover", at(&u, &good, "spacing = 600", 2));
    insta::assert_snapshot!("lsp_hover_field", h["contents"]["value"].as_str().unwrap());
    let h = c.request("textDocument/hover", at(&u, &good, "600 mm", 1));
    assert_eq!(
        h["contents"]["value"],
        json!("`600 mm` = 0.6 m (length (m))")
    );
    // Completion: the fields of the enclosing `zimmermann` block; stdlib modules after `use`.
    let items = c.request("textDocument/completion", at(&u, &good, "spacing = 600", 0));
    let labels: Vec<&str> = items
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"wheel_load") && labels.contains(&"sleeper_area"),
        "{labels:?}"
    );
    let typed = format!("use stdlib.\n{good}");
    change(&mut c, &u, 3, &typed);
    let items = c.request("textDocument/completion", at(&u, &typed, "use stdlib.", 11));
    let labels: Vec<&str> = items
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"pads") && labels.contains(&"rails"),
        "{labels:?}"
    );
    // Formatting: one edit to the text `dvti fmt` writes.
    let loose = good.replace("spacing = 600 mm", "spacing   =  600 mm");
    change(&mut c, &u, 4, &loose);
    let edits = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": u}, "options": {"tabSize": 2, "insertSpaces": true}}),
    );
    let edits = edits.as_array().unwrap();
    assert_eq!(edits.len(), 1);
    std::fs::write(&path, &loose).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dvti"))
        .args(["fmt", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        edits[0]["newText"].as_str().unwrap(),
        std::fs::read_to_string(&path).unwrap()
    );
    // The quick fix of the unknown field: replace it with the suggestion.
    change(&mut c, &u, 6, &bad);
    let diags = c.diagnostics(&u, 6);
    let unknown: Vec<Value> = diags
        .into_iter()
        .filter(|d| d["code"] == json!("dvti::unknown_field"))
        .collect();
    let actions = c.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": u}, "range": unknown[0]["range"],
               "context": {"diagnostics": unknown}}),
    );
    let edit = &actions[0]["edit"]["changes"][&u][0];
    assert_eq!(actions[0]["title"], json!("Replace with `spacing`"));
    assert_eq!(edit["newText"], json!("spacing"));
    assert_eq!(edit["range"]["start"], json!({"line": 16, "character": 4}));
    // Semantic tokens: five numbers per token, the first a comment on line 0.
    change(&mut c, &u, 8, &good);
    let toks = c.request(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": u}}),
    );
    let data = toks["data"].as_array().unwrap();
    assert!(data.len() > 100 && data.len() % 5 == 0, "{toks}");
    assert_eq!(
        data[..5],
        [
            json!(0),
            json!(0),
            json!(good.lines().next().unwrap().chars().count()),
            json!(0),
            json!(0)
        ]
    );
    // Any bytes: the server answers the next request.
    change(&mut c, &u, 7, "scenario { [[[ \u{0}\u{202e} \"unterminated");
    assert!(!c.diagnostics(&u, 7).is_empty());
    let h = c.request("textDocument/hover", at(&u, "scenario", "scenario", 3));
    assert!(h.is_null() || h["contents"].is_object(), "{h}");
    c.shutdown();
}

#[test]
fn symbols_and_definitions_across_imports_and_the_stdlib() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("scenarios/model4_section4.dvti");
    let text = std::fs::read_to_string(&path).unwrap();
    let u = uri(&path);
    let mut c = Client::start();
    open(&mut c, &u, &text);
    let symbols = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": u}}),
    );
    let names: Vec<String> = symbols
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            format!(
                "{} {}",
                s["detail"].as_str().unwrap(),
                s["name"].as_str().unwrap()
            )
        })
        .collect();
    assert_eq!(
        names,
        [
            "scenario model4_2012",
            "scenario model4_2014",
            "scenario model4_2012_geometry_only",
            "scenario model4_2014_geometry_only"
        ]
    );
    let def = |c: &mut Client, needle: &str, extra: usize| {
        let l = c.request("textDocument/definition", at(&u, &text, needle, extra));
        let file = l["uri"]
            .as_str()
            .unwrap_or("")
            .rsplit('/')
            .next()
            .unwrap_or("")
            .to_string();
        (file, l["range"]["start"]["line"].as_u64().unwrap_or(0) + 1)
    };
    let line_of = |file: &str, decl: &str| {
        let t = std::fs::read_to_string(root.join(file)).unwrap();
        t.lines().position(|l| l.starts_with(decl)).unwrap() as u64 + 1
    };
    // Hover on a field: the schema, and the resolved value with where it comes from (the
    // stdlib line and its comment, reached through the scenario's field).
    let h = c.request(
        "textDocument/hover",
        at(&u, &text, "wheel_load = dissertation", 3),
    );
    let h = h["contents"]["value"].as_str().unwrap().to_string();
    // Paths relative to the checkout, wherever it is.
    let resolved =
        h[h.find("**resolved in").unwrap()..].replace(&format!("{}/", root.display()), "");
    insta::assert_snapshot!("lsp_hover_provenance", resolved);
    // In the file (`extends model4_2012`), in an imported file, in the stdlib.
    assert_eq!(
        def(&mut c, "extends model4_2012", 10),
        (
            "model4_section4.dvti".into(),
            line_of("scenarios/model4_section4.dvti", "scenario model4_2012 ")
        )
    );
    assert_eq!(
        def(&mut c, "sections.section4_inside", 12),
        (
            "sections.dvti".into(),
            line_of("scenarios/sections.dvti", "track section4_inside ")
        )
    );
    assert_eq!(
        def(&mut c, "vehicle = locomotive_bobo", 12),
        (
            "vehicles.dvti".into(),
            line_of("stdlib/vehicles.dvti", "vehicle locomotive_bobo ")
        )
    );
    c.shutdown();
}

/// Random edits of the shipped scenarios (deletions and insertions of arbitrary characters at
/// arbitrary places) sent to one server: every version gets its diagnostics, hover and
/// completion anywhere get an answer, and the server shuts down cleanly at the end.
#[test]
fn the_server_survives_random_edits_of_the_shipped_scenarios() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};
    use std::cell::RefCell;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "dvti"))
        .collect();
    files.sort();
    let texts: Vec<String> = files
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let client = RefCell::new(Client::start());
    let version = RefCell::new(0);
    for (p, t) in files.iter().zip(&texts) {
        open(&mut client.borrow_mut(), &uri(p), t);
    }
    let edit = (
        any::<prop::sample::Index>(),
        0..40usize,
        prop::collection::vec(any::<char>(), 0..12),
    );
    let strategy = (
        0..files.len(),
        prop::collection::vec(edit, 1..6),
        any::<prop::sample::Index>(),
    );
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(24);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&strategy, |(f, edits, cursor)| {
            let mut t = texts[f].clone();
            for (at, del, ins) in edits {
                let mut a = at.index(t.len() + 1);
                while !t.is_char_boundary(a) {
                    a -= 1;
                }
                let mut b = (a + del).min(t.len());
                while !t.is_char_boundary(b) {
                    b += 1;
                }
                t.replace_range(a..b, &ins.into_iter().collect::<String>());
            }
            let u = uri(&files[f]);
            let mut c = client.borrow_mut();
            let mut v = version.borrow_mut();
            *v += 2;
            change(&mut c, &u, *v, &t);
            let _ = c.diagnostics(&u, *v);
            let off = cursor.index(t.len() + 1);
            let line = t[..t.floor_char_boundary(off)].matches('\n').count();
            let pos =
                json!({"textDocument": {"uri": u}, "position": {"line": line, "character": 3}});
            let _ = c.request("textDocument/hover", pos.clone());
            let _ = c.request("textDocument/completion", pos.clone());
            let _ = c.request("textDocument/definition", pos);
            let toks = c.request(
                "textDocument/semanticTokens/full",
                json!({"textDocument": {"uri": u}}),
            );
            prop_assert_eq!(toks["data"].as_array().map_or(1, |d| d.len() % 5), 0);
            Ok(())
        })
        .unwrap();
    client.into_inner().shutdown();
}

/// The TextMate grammar names every block kind the language has.
#[test]
fn the_textmate_grammar_knows_every_block_kind() {
    let g: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/editors/dvti.tmLanguage.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let decl = g["repository"]["declaration"]["match"].as_str().unwrap();
    for k in dvti::resolve::top_kinds() {
        assert!(
            decl.contains(&format!("|{k}|"))
                || decl.contains(&format!("({k}|"))
                || decl.contains(&format!("|{k})")),
            "{k}"
        );
    }
}
