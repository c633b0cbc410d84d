//! `gear lsp` driven as an editor drives it: the built binary spawned, JSON-RPC messages
//! with Content-Length framing on its stdin and stdout, over shipped models.

use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn uri_of(path: &Path) -> String {
    format!("file://{}", path.display()).replace(' ', "%20")
}

/// A language client: the server process, its stdin, and the messages it sent.
struct Client {
    child: Child,
    stdin: ChildStdin,
    incoming: Receiver<Value>,
    next_id: i64,
    /// Notifications received while waiting for a response.
    notifications: Vec<Value>,
}

fn read_message(r: &mut impl BufRead) -> Option<Value> {
    let mut length = None;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(n) = line.strip_prefix("Content-Length: ") {
            length = n.parse::<usize>().ok();
        }
    }
    let mut body = vec![0; length?];
    r.read_exact(&mut body).ok()?;
    serde_json::from_slice(&body).ok()
}

impl Client {
    fn start() -> Client {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gear"))
            .arg("lsp")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start gear lsp");
        let stdin = child.stdin.take().expect("stdin");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, incoming) = channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(stdout);
            while let Some(m) = read_message(&mut r) {
                if tx.send(m).is_err() {
                    break;
                }
            }
        });
        let mut c = Client {
            child,
            stdin,
            incoming,
            next_id: 0,
            notifications: Vec::new(),
        };
        let init = c.request(
            "initialize",
            json!({ "processId": null, "rootUri": null, "capabilities": {} }),
        );
        let caps = &init["capabilities"];
        for feature in [
            "hoverProvider",
            "definitionProvider",
            "referencesProvider",
            "completionProvider",
            "documentSymbolProvider",
            "documentFormattingProvider",
            "renameProvider",
        ] {
            assert!(!caps[feature].is_null(), "{feature} not announced: {caps}");
        }
        assert_eq!(caps["textDocumentSync"], json!(1), "full synchronisation");
        assert_eq!(caps["positionEncoding"], json!("utf-16"));
        c.notify("initialized", json!({}));
        c
    }

    fn send(&mut self, msg: Value) {
        let body = msg.to_string();
        write!(self.stdin, "Content-Length: {}\r\n\r\n{body}", body.len()).expect("write");
        self.stdin.flush().expect("flush");
    }

    fn notify(&mut self, method: &str, params: Value) {
        self.send(json!({ "jsonrpc": "2.0", "method": method, "params": params }));
    }

    fn receive(&mut self) -> Value {
        self.incoming
            .recv_timeout(Duration::from_secs(120))
            .expect("the server answers")
    }

    /// Send a request; its result (an error response fails the test).
    fn request(&mut self, method: &str, params: Value) -> Value {
        let r = self.request_raw(method, params);
        assert!(r.get("error").is_none(), "{method} failed: {r}");
        r["result"].clone()
    }

    fn request_raw(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        self.send(json!({ "jsonrpc": "2.0", "id": id, "method": method, "params": params }));
        loop {
            let m = self.receive();
            if m["id"] == json!(id) {
                return m;
            }
            self.notifications.push(m);
        }
    }

    /// The next `publishDiagnostics` for `uri`.
    fn diagnostics(&mut self, uri: &str) -> Vec<Value> {
        if let Some(i) = self.notifications.iter().position(|n| {
            n["method"] == "textDocument/publishDiagnostics" && n["params"]["uri"] == uri
        }) {
            let n = self.notifications.remove(i);
            return n["params"]["diagnostics"]
                .as_array()
                .cloned()
                .unwrap_or_default();
        }
        loop {
            let m = self.receive();
            if m["method"] == "textDocument/publishDiagnostics" && m["params"]["uri"] == uri {
                return m["params"]["diagnostics"]
                    .as_array()
                    .cloned()
                    .unwrap_or_default();
            }
            self.notifications.push(m);
        }
    }

    fn open(&mut self, uri: &str, text: &str) -> Vec<Value> {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": uri, "languageId": "gear", "version": 1, "text": text } }),
        );
        self.diagnostics(uri)
    }

    fn change(&mut self, uri: &str, version: i64, text: &str) -> Vec<Value> {
        self.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": uri, "version": version }, "contentChanges": [{ "text": text }] }),
        );
        self.diagnostics(uri)
    }

    fn at(&mut self, method: &str, uri: &str, pos: Value, extra: Value) -> Value {
        let mut params = json!({ "textDocument": { "uri": uri }, "position": pos });
        if let (Some(p), Some(e)) = (params.as_object_mut(), extra.as_object()) {
            p.extend(e.clone());
        }
        self.request(method, params)
    }

    /// `shutdown`, then `exit`: the server ends with status 0.
    fn finish(mut self) {
        assert_eq!(self.request("shutdown", Value::Null), Value::Null);
        self.notify("exit", Value::Null);
        let status = self.child.wait().expect("wait");
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = e.read_to_string(&mut err);
        }
        assert!(status.success(), "gear lsp exited with {status}: {err}");
    }
}

/// The LSP position (UTF-16 code units) of byte `offset`, computed apart from the server.
fn position(text: &str, offset: usize) -> Value {
    let before = &text[..offset];
    let line = before.matches('\n').count();
    let start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let character: usize = before[start..].chars().map(char::len_utf16).sum();
    json!({ "line": line, "character": character })
}

/// The position of the `nth` occurrence of `needle` (0-based), `shift` bytes into it.
fn find(text: &str, needle: &str, nth: usize, shift: usize) -> Value {
    let at = text
        .match_indices(needle)
        .nth(nth)
        .map(|(i, _)| i)
        .expect(needle);
    position(text, at + shift)
}

/// Byte offset of an LSP position, for applying the server's edits.
fn offset(text: &str, pos: &Value) -> usize {
    let line = pos["line"].as_u64().unwrap_or(0) as usize;
    let character = pos["character"].as_u64().unwrap_or(0) as usize;
    let start: usize = text.split_inclusive('\n').take(line).map(str::len).sum();
    let mut units = 0;
    for (i, c) in text[start..].char_indices() {
        if units >= character || c == '\n' {
            return start + i;
        }
        units += c.len_utf16();
    }
    text.len()
}

fn apply(text: &str, edits: &[Value]) -> String {
    let mut spans: Vec<(usize, usize, String)> = edits
        .iter()
        .map(|e| {
            (
                offset(text, &e["range"]["start"]),
                offset(text, &e["range"]["end"]),
                e["newText"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect();
    spans.sort_by_key(|s| std::cmp::Reverse(s.0));
    let mut out = text.to_string();
    for (a, b, t) in spans {
        out.replace_range(a..b, &t);
    }
    out
}

/// `gear check --format json` of `text` written to `path`: one JSON object per diagnostic.
fn check_json(path: &Path, text: &str) -> Vec<Value> {
    std::fs::write(path, text).expect("write model");
    let out = Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(["check", "--format", "json"])
        .arg(path)
        .output()
        .expect("gear check");
    String::from_utf8_lossy(&out.stderr)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect()
}

/// Each LSP diagnostic is `gear check`'s: the same code, message (then its notes and
/// help), primary range and other labels, and as `data` the same JSON object.
fn assert_same_diagnostics(text: &str, lsp: &[Value], check: &[Value]) {
    assert_eq!(lsp.len(), check.len(), "lsp {lsp:?}\ncheck {check:?}");
    for (l, c) in lsp.iter().zip(check) {
        assert_eq!(l["code"], c["code"]);
        assert_eq!(l["source"], "gear");
        assert!(l["message"]
            .as_str()
            .unwrap_or_default()
            .starts_with(c["message"].as_str().unwrap_or("?")));
        if let Some(h) = c["help"].as_str() {
            assert!(l["message"]
                .as_str()
                .unwrap_or_default()
                .ends_with(&format!("help: {h}")));
        }
        assert_eq!(
            l["data"], *c,
            "data is the `gear check --format json` object"
        );
        assert_eq!(
            l["severity"],
            json!(if c["severity"] == "error" { 1 } else { 2 })
        );
        let labels = c["labels"].as_array().cloned().unwrap_or_default();
        // Columns of `gear check` count characters from 1; LSP counts UTF-16 units from 0.
        let lsp_pos = |line: &Value, col: &Value| {
            let line = line.as_u64().unwrap_or(1) as usize - 1;
            let col = col.as_u64().unwrap_or(1) as usize - 1;
            let start: usize = text.split_inclusive('\n').take(line).map(str::len).sum();
            let units: usize = text[start..].chars().take(col).map(char::len_utf16).sum();
            json!({ "line": line, "character": units })
        };
        let primary = labels
            .iter()
            .find(|x| x["primary"] == true)
            .expect("a primary label");
        assert_eq!(
            l["range"]["start"],
            lsp_pos(&primary["line"], &primary["column"])
        );
        assert_eq!(
            l["range"]["end"],
            lsp_pos(&primary["end_line"], &primary["end_column"])
        );
        let others: Vec<&Value> = labels
            .iter()
            .filter(|x| !std::ptr::eq(*x, primary))
            .collect();
        let related = l["relatedInformation"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        assert_eq!(related.len(), others.len());
        for (r, o) in related.iter().zip(others) {
            assert_eq!(r["message"], o["message"]);
            assert_eq!(
                r["location"]["range"]["start"],
                lsp_pos(&o["line"], &o["column"])
            );
        }
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gear-lsp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A model with non-ASCII text before its errors on the same line (`ä` is 2 bytes and
/// 1 UTF-16 unit, `𝜔` 4 bytes and 2 units), and a name declared twice (a second label).
const BROKEN: &str = "// Zahnräder: µ and ° and 𝜔
node a { }
node b { }
gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
mesh m { pinion = p  gear = w  stiffness = 3e8 N/m }
node a { }
model pair { title = \"Zahnräder 𝜔\"  dofs = torsional  reference = p  speed = 1000 N }
";

#[test]
fn diagnostics_on_open_and_change_equal_gear_check() {
    let dir = temp_dir("diagnostics");
    let path = dir.join("broken model.gear");
    let uri = uri_of(&path);
    let want = check_json(&path, BROKEN);
    assert!(want.len() >= 2, "{want:?}");
    assert!(
        want.iter()
            .any(|d| d["labels"].as_array().is_some_and(|l| l.len() > 1)),
        "a diagnostic with related labels"
    );
    let mut c = Client::start();
    let got = c.open(&uri, BROKEN);
    assert_same_diagnostics(BROKEN, &got, &want);
    // The `speed = 1000 N` error sits after `𝜔` on its line: 2 UTF-16 units, 1 character.
    let speed = got
        .iter()
        .find(|d| d["code"] == "E0302")
        .expect("E0302 for a force as a speed");
    assert_eq!(speed["range"]["start"], find(BROKEN, "1000 N", 0, 0));

    // A change that fixes the errors: the warning `gear check` still gives (no ground).
    let fixed = BROKEN
        .replacen("node a { }\nmodel", "model", 1)
        .replace("1000 N", "1000 rpm");
    let want = check_json(&path, &fixed);
    assert_eq!(
        want.iter().map(|d| d["code"].clone()).collect::<Vec<_>>(),
        [json!("W0801")]
    );
    assert_same_diagnostics(&fixed, &c.change(&uri, 2, &fixed), &want);
    // Grounded, the model is clean: an empty list clears the editor's diagnostics.
    let clean = fixed.replacen(
        "node b { }",
        "node b { }\nbearing g { at = a  krz = 1e6 N*m/rad }",
        1,
    );
    assert!(
        check_json(&path, &clean).is_empty(),
        "{:?}",
        check_json(&path, &clean)
    );
    assert!(c.change(&uri, 3, &clean).is_empty());
    // A change that breaks the syntax: the parser's one error.
    let syntax = clean.replace("teeth = 40", "teeth 40");
    let want = check_json(&path, &syntax);
    assert_eq!(want.len(), 1);
    assert_same_diagnostics(&syntax, &c.change(&uri, 4, &syntax), &want);
    // Closing clears them.
    c.notify(
        "textDocument/didClose",
        json!({ "textDocument": { "uri": uri } }),
    );
    assert!(c.diagnostics(&uri).is_empty());
    c.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

fn hover_text(c: &mut Client, uri: &str, pos: Value) -> String {
    let h = c.at("textDocument/hover", uri, pos, json!({}));
    h["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// The mean stiffness `gear build --emit summary` prints for a mesh (N/m), as text.
fn build_summary_k(model: &Path, mesh: &str) -> String {
    // Columns: ... mesh Hz, k N/m, phase.
    build_summary_column(model, mesh, 2)
}

/// Column `from_end` (1 = the last) of mesh `mesh`'s row in `gear build --emit summary`.
fn build_summary_column(model: &Path, mesh: &str, from_end: usize) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(["build", "--emit", "summary"])
        .arg(model)
        .output()
        .expect("gear build");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let row = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some(mesh) && l.contains(" -> "))
        .expect("the mesh's row")
        .to_string();
    let cols: Vec<&str> = row.split_whitespace().collect();
    cols[cols.len() - from_end].to_string()
}

#[test]
fn hover_definition_references_on_a_shipped_model() {
    let path = root().join("models/helical_pair.gear");
    let text = std::fs::read_to_string(&path).expect("model");
    let uri = uri_of(&path);
    let mut c = Client::start();
    assert!(
        c.open(&uri, &text).is_empty(),
        "the shipped model checks clean"
    );

    // A mesh: its mean stiffness as `gear build` assembles it (helical_analytic: the mean
    // of the sampled k_l(u)), and its contact ratio.
    let k = build_summary_k(&path, "m");
    let h = hover_text(&mut c, &uri, find(&text, "mesh m {", 0, 5));
    assert!(h.contains(&format!("mean stiffness: {k} N/m")), "{h}");
    assert!(h.contains("eps_alpha"), "{h}");
    // A helical pair's overlap ratio (the same `MeshElement.overlap_ratio` as --explain).
    assert!(h.contains("overlap ratio eps_beta: 1.4"), "{h}");
    // Its mesh frequency is the one `gear build` reports (`Model::mesh_frequency_hz`).
    let hz = build_summary_column(&path, "m", 3);
    assert!(h.contains(&format!("mesh frequency: {hz} Hz")), "{h}");
    // A gear: mass and inertias derived from its blank, pitch radius, speed.
    let h = hover_text(&mut c, &uri, find(&text, "gear pinion {", 0, 6));
    assert!(
        h.contains("- mass: ") && h.contains("polar inertia") && h.contains("speed: 3000 rpm"),
        "{h}"
    );
    assert!(
        h.contains("pitch_radius = 39.9067 mm"),
        "the --explain derivation: {h}"
    );
    // A param: as written and in SI.
    let h = hover_text(&mut c, &uri, find(&text, "face_width = B", 0, 13));
    assert!(h.contains("40 mm = 0.04 m (SI)"), "{h}");
    // A property key: the schema's documentation with unit and default.
    let h = hover_text(&mut c, &uri, find(&text, "pressure_angle = alpha_n", 0, 2));
    assert!(
        h.contains("**mesh.pressure_angle**") && h.contains("default `20 deg`"),
        "{h}"
    );

    // Definition of `steel` from `material = steel` in gear `pinion`.
    let d = c.at(
        "textDocument/definition",
        &uri,
        find(&text, "material = steel", 0, 12),
        json!({}),
    );
    assert_eq!(d[0]["range"]["start"], find(&text, "material steel", 0, 9));
    assert_eq!(d[0]["uri"], json!(uri));
    // References of `k_r`: the declaration and four uses.
    let r = c.at(
        "textDocument/references",
        &uri,
        find(&text, "param k_r", 0, 7),
        json!({ "context": { "includeDeclaration": true } }),
    );
    let starts: Vec<Value> = r
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|l| l["range"]["start"].clone())
        .collect();
    let want: Vec<Value> = text
        .match_indices("k_r")
        .filter(|(i, _)| !text[*i..].starts_with("k_r_"))
        .map(|(i, _)| position(&text, i))
        .collect();
    assert_eq!(starts.len(), 5);
    assert_eq!(starts, want);
    c.finish();
}

#[test]
fn templates_and_their_instances() {
    let path = root().join("models/star_gearbox_lateral.gear");
    let text = std::fs::read_to_string(&path).expect("model");
    let uri = uri_of(&path);
    let mut c = Client::start();
    assert!(c.open(&uri, &text).is_empty());
    // `star1` in `use star(p = star1, ...)` is the gear the template makes there: its
    // definition is that `use` and the template's `gear {p}`.
    let d = c.at(
        "textDocument/definition",
        &uri,
        find(&text, "p = star1", 0, 5),
        json!({}),
    );
    assert_eq!(
        d[0]["range"]["start"],
        find(&text, "use star(p = star1", 0, 0)
    );
    assert_eq!(d[1]["range"]["start"], find(&text, "gear {p} {", 0, 5));
    let h = hover_text(&mut c, &uri, find(&text, "p = star1", 0, 5));
    assert!(
        h.contains("**gear** `star1`") && h.contains("speed:"),
        "{h}"
    );
    // The template `star`: declared once, used five times.
    let r = c.at(
        "textDocument/references",
        &uri,
        find(&text, "template star", 0, 10),
        json!({ "context": { "includeDeclaration": false } }),
    );
    assert_eq!(r.as_array().map(Vec::len), Some(5));
    // Its parameter `theta`: the declaration, four uses in the body, five arguments.
    let r = c.at(
        "textDocument/references",
        &uri,
        find(&text, "star(p, theta)", 0, 8),
        json!({ "context": { "includeDeclaration": true } }),
    );
    assert_eq!(r.as_array().map(Vec::len), Some(1 + 4 + 5), "{r}");
    c.finish();
}

fn labels(items: &Value) -> Vec<String> {
    items
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .filter_map(|i| i["label"].as_str().map(String::from))
        .collect()
}

#[test]
fn completion_outline_formatting_rename() {
    let path = root().join("models/kahraman_spur.gear");
    let text = std::fs::read_to_string(&path).expect("model");
    let uri = uri_of(&path);
    let mut c = Client::start();
    assert!(c.open(&uri, &text).is_empty());

    // Item kinds and keywords at the start of a top-level line.
    let l = labels(&c.at(
        "textDocument/completion",
        &uri,
        find(&text, "\nmesh ", 0, 1),
        json!({}),
    ));
    for k in ["gear", "mesh", "shaft", "bearing", "param", "template"] {
        assert!(l.iter().any(|x| x == k), "{k} in {l:?}");
    }
    // The properties of the item kind being edited, with their form.
    let gear_body = text.find("gear pinion {").expect("gear pinion");
    let in_gear = text[gear_body..]
        .find('\n')
        .map(|i| gear_body + i + 1)
        .expect("body");
    let items = c.at(
        "textDocument/completion",
        &uri,
        position(&text, in_gear),
        json!({}),
    );
    let fw = items
        .as_array()
        .and_then(|a| a.iter().find(|i| i["label"] == "face_width"))
        .cloned()
        .expect("face_width");
    assert_eq!(fw["detail"], "a length (m)");
    assert!(
        !labels(&items).contains(&"stiffness".to_string()),
        "not a gear property"
    );
    // Units after a number, of the property's dimension.
    let edited = text.replacen("face_width = b", "face_width = 20 ", 1);
    c.change(&uri, 2, &edited);
    let at = edited.find("face_width = 20 ").expect("edit") + "face_width = 20 ".len();
    let l = labels(&c.at(
        "textDocument/completion",
        &uri,
        position(&edited, at),
        json!({}),
    ));
    assert_eq!(l, ["m", "mm", "um"]);
    // Names in scope of the kind a reference takes: `pinion = ` offers the gears.
    let edited = text.replacen("pinion = pinion", "pinion = ", 1);
    c.change(&uri, 3, &edited);
    let at = edited.find("pinion = \n").expect("edit") + "pinion = ".len();
    let l = labels(&c.at(
        "textDocument/completion",
        &uri,
        position(&edited, at),
        json!({}),
    ));
    assert_eq!(l, ["pinion", "wheel"]);
    c.change(&uri, 4, &text);

    // The outline: every item, under its name, with its kind.
    let symbols = c.request(
        "textDocument/documentSymbol",
        json!({ "textDocument": { "uri": uri } }),
    );
    let names: Vec<(String, String)> = symbols
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .map(|s| {
            (
                s["name"].as_str().unwrap_or("").to_string(),
                s["detail"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    assert!(
        names.contains(&("spur_mesh".into(), "mesh".into())),
        "{names:?}"
    );
    assert!(
        names.contains(&("pinion".into(), "gear".into())),
        "{names:?}"
    );

    // Formatting: the canonical text `gear fmt` writes.
    let messy = text.replacen("teeth = ", "teeth =      ", 1);
    c.change(&uri, 5, &messy);
    let edits = c.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": uri }, "options": { "tabSize": 2, "insertSpaces": true } }),
    );
    let edits = edits.as_array().cloned().unwrap_or_default();
    assert_eq!(apply(&messy, &edits), text);

    // Rename the param `b` everywhere; the result checks as before.
    c.change(&uri, 6, &text);
    let r = c.at(
        "textDocument/rename",
        &uri,
        find(&text, "param b ", 0, 6),
        json!({ "newName": "face" }),
    );
    let edits = r["changes"][uri.as_str()]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let uses = text.match_indices(" b\n").count() + 1;
    assert_eq!(edits.len(), uses, "{r}");
    let renamed = apply(&text, &edits);
    assert!(renamed.contains("param face = 20 mm"));
    let dir = temp_dir("rename");
    assert!(check_json(&dir.join("renamed.gear"), &renamed).is_empty());
    // A name already taken is refused.
    let r = c.request_raw(
        "textDocument/rename",
        json!({ "textDocument": { "uri": uri }, "position": find(&text, "param b ", 0, 6), "newName": "T" }),
    );
    assert!(
        r["error"]["message"]
            .as_str()
            .unwrap_or_default()
            .contains("already declared"),
        "{r}"
    );
    c.finish();
    let _ = std::fs::remove_dir_all(&dir);
}
