//! `gear lsp`: the Language Server Protocol over standard input and output.
//!
//! The server keeps each open document's text and analysis ([`document::Document`]) and
//! answers from them: diagnostics after every open and change (the checker's own, so
//! they equal `gear check`'s), hover, definition, references, completion, the outline,
//! formatting (the canonical formatter) and rename. Documents are synchronised in full.
//! Positions are UTF-16 code units, as the protocol's default encoding counts them.
//!
//! Architecture invariant: this module reads the checker's outcome, the AST, the
//! schema and the lowered element graph; nothing else in the crate depends on it.

mod complete;
mod document;
mod features;
mod hover;
mod symbols;
#[cfg(test)]
mod tests;

use document::{file_path, Document};
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types as lt;
use lsp_types::notification::{self as notif, Notification as _};
use lsp_types::request::{self as req, Request as _};
use std::collections::HashMap;

/// Why the server stopped other than by `shutdown` and `exit`.
#[derive(Debug, thiserror::Error)]
pub(crate) enum LspError {
    #[error("the language client broke the protocol: {0}")]
    Protocol(String),
    #[error("the language client closed the connection: {0}")]
    Io(#[from] std::io::Error),
}

impl From<lsp_server::ProtocolError> for LspError {
    fn from(e: lsp_server::ProtocolError) -> Self {
        LspError::Protocol(e.to_string())
    }
}

/// What the server can do, announced at `initialize`.
fn capabilities() -> lt::ServerCapabilities {
    lt::ServerCapabilities {
        position_encoding: Some(lt::PositionEncodingKind::UTF16),
        text_document_sync: Some(lt::TextDocumentSyncCapability::Kind(
            lt::TextDocumentSyncKind::FULL,
        )),
        hover_provider: Some(lt::HoverProviderCapability::Simple(true)),
        definition_provider: Some(lt::OneOf::Left(true)),
        references_provider: Some(lt::OneOf::Left(true)),
        document_symbol_provider: Some(lt::OneOf::Left(true)),
        document_formatting_provider: Some(lt::OneOf::Left(true)),
        rename_provider: Some(lt::OneOf::Left(true)),
        completion_provider: Some(lt::CompletionOptions {
            trigger_characters: Some(vec!["=".into(), "(".into(), ",".into()]),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// Serve one client on standard input and output until it sends `exit`.
pub(crate) fn run_stdio() -> Result<(), LspError> {
    let (connection, io_threads) = Connection::stdio();
    let init = serde_json::json!({
        "capabilities": capabilities(),
        "serverInfo": { "name": "gear", "version": env!("CARGO_PKG_VERSION") },
    });
    let (id, _params) = connection.initialize_start()?;
    connection.initialize_finish(id, init)?;
    let mut server = Server {
        connection: &connection,
        documents: HashMap::new(),
    };
    server.serve()?;
    drop(connection);
    io_threads.join()?;
    Ok(())
}

struct Server<'a> {
    connection: &'a Connection,
    documents: HashMap<String, Document>,
}

impl Server<'_> {
    fn serve(&mut self) -> Result<(), LspError> {
        for msg in &self.connection.receiver {
            match msg {
                Message::Request(r) => {
                    if self.connection.handle_shutdown(&r)? {
                        return Ok(());
                    }
                    let response = self.request(r);
                    self.send(Message::Response(response))?;
                }
                Message::Notification(n) => self.notification(n)?,
                Message::Response(_) => {}
            }
        }
        Ok(())
    }

    fn send(&self, msg: Message) -> Result<(), LspError> {
        self.connection
            .sender
            .send(msg)
            .map_err(|e| LspError::Protocol(e.to_string()))
    }

    fn notification(&mut self, n: Notification) -> Result<(), LspError> {
        let uri = match n.method.as_str() {
            notif::DidOpenTextDocument::METHOD => {
                let p: lt::DidOpenTextDocumentParams = params(n.params)?;
                self.update(p.text_document.uri.as_str(), p.text_document.text);
                p.text_document.uri
            }
            notif::DidChangeTextDocument::METHOD => {
                let p: lt::DidChangeTextDocumentParams = params(n.params)?;
                // Full synchronisation: the last change is the whole text.
                let Some(change) = p.content_changes.into_iter().last() else {
                    return Ok(());
                };
                self.update(p.text_document.uri.as_str(), change.text);
                p.text_document.uri
            }
            notif::DidCloseTextDocument::METHOD => {
                let p: lt::DidCloseTextDocumentParams = params(n.params)?;
                self.documents.remove(p.text_document.uri.as_str());
                return self.publish(&p.text_document.uri, Vec::new());
            }
            _ => return Ok(()),
        };
        let diagnostics = self.diagnostics(&uri);
        self.publish(&uri, diagnostics)
    }

    fn update(&mut self, uri: &str, text: String) {
        let path = file_path(uri);
        let doc = Document::new(text, path.as_ref(), self.documents.get(uri));
        self.documents.insert(uri.to_string(), doc);
    }

    fn diagnostics(&self, uri: &lt::Uri) -> Vec<lt::Diagnostic> {
        let Some(doc) = self.documents.get(uri.as_str()) else {
            return Vec::new();
        };
        let path = file_path(uri.as_str());
        let name = path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| uri.as_str().to_string());
        doc.outcome
            .diagnostics
            .iter()
            .map(|d| features::diagnostic(doc, uri, &name, d))
            .collect()
    }

    fn publish(&self, uri: &lt::Uri, diagnostics: Vec<lt::Diagnostic>) -> Result<(), LspError> {
        let p = lt::PublishDiagnosticsParams::new(uri.clone(), diagnostics, None);
        self.send(Message::Notification(Notification::new(
            notif::PublishDiagnostics::METHOD.to_string(),
            p,
        )))
    }

    fn request(&mut self, r: Request) -> Response {
        let id = r.id.clone();
        match self.answer(r) {
            Ok(value) => Response::new_ok(id, value),
            Err(Failure(code, message)) => Response::new_err(id, code as i32, message),
        }
    }

    /// The result of one request, or why there is none.
    fn answer(&self, r: Request) -> Result<serde_json::Value, Failure> {
        let at = |doc: &Document, p: &lt::TextDocumentPositionParams| doc.offset(p.position);
        match r.method.as_str() {
            req::HoverRequest::METHOD => {
                let p: lt::HoverParams = request_params(r.params)?;
                let doc = self.document(&p.text_document_position_params.text_document.uri)?;
                let found = hover::hover(doc, at(doc, &p.text_document_position_params));
                to_value(found.map(|(text, span)| lt::Hover {
                    contents: lt::HoverContents::Markup(lt::MarkupContent {
                        kind: lt::MarkupKind::Markdown,
                        value: text,
                    }),
                    range: Some(doc.range(span)),
                }))
            }
            req::GotoDefinition::METHOD => {
                let p: lt::GotoDefinitionParams = request_params(r.params)?;
                let pos = &p.text_document_position_params;
                let doc = self.document(&pos.text_document.uri)?;
                let spans = features::definition(doc, at(doc, pos));
                to_value(locations(doc, &pos.text_document.uri, &spans))
            }
            req::References::METHOD => {
                let p: lt::ReferenceParams = request_params(r.params)?;
                let pos = &p.text_document_position;
                let doc = self.document(&pos.text_document.uri)?;
                let spans = features::references(doc, at(doc, pos), p.context.include_declaration);
                to_value(locations(doc, &pos.text_document.uri, &spans))
            }
            req::Completion::METHOD => {
                let p: lt::CompletionParams = request_params(r.params)?;
                let pos = &p.text_document_position;
                let doc = self.document(&pos.text_document.uri)?;
                to_value(complete::complete(doc, at(doc, pos)))
            }
            req::DocumentSymbolRequest::METHOD => {
                let p: lt::DocumentSymbolParams = request_params(r.params)?;
                to_value(features::outline(self.document(&p.text_document.uri)?))
            }
            req::Formatting::METHOD => {
                let p: lt::DocumentFormattingParams = request_params(r.params)?;
                let edits = features::format(self.document(&p.text_document.uri)?)
                    .map_err(|m| Failure(ErrorCode::RequestFailed, m))?;
                to_value(edits)
            }
            req::Rename::METHOD => {
                let p: lt::RenameParams = request_params(r.params)?;
                let pos = &p.text_document_position;
                let doc = self.document(&pos.text_document.uri)?;
                let spans = features::rename(doc, at(doc, pos), &p.new_name)
                    .map_err(|m| Failure(ErrorCode::RequestFailed, m))?;
                to_value(features::edits(
                    doc,
                    &pos.text_document.uri,
                    &spans,
                    &p.new_name,
                ))
            }
            other => Err(Failure(
                ErrorCode::MethodNotFound,
                format!("`{other}` is not supported"),
            )),
        }
    }

    fn document(&self, uri: &lt::Uri) -> Result<&Document, Failure> {
        self.documents.get(uri.as_str()).ok_or_else(|| {
            Failure(
                ErrorCode::InvalidParams,
                format!("`{}` is not open", uri.as_str()),
            )
        })
    }
}

/// A request's error: its JSON-RPC code and message.
struct Failure(ErrorCode, String);

fn params<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> Result<T, LspError> {
    serde_json::from_value(v).map_err(|e| LspError::Protocol(e.to_string()))
}

fn request_params<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> Result<T, Failure> {
    serde_json::from_value(v).map_err(|e| Failure(ErrorCode::InvalidParams, e.to_string()))
}

fn to_value<T: serde::Serialize>(v: T) -> Result<serde_json::Value, Failure> {
    serde_json::to_value(v).map_err(|e| Failure(ErrorCode::InternalError, e.to_string()))
}

fn locations(
    doc: &Document,
    uri: &lt::Uri,
    spans: &[crate::syntax::ast::Span],
) -> Vec<lt::Location> {
    spans
        .iter()
        .map(|s| lt::Location::new(uri.clone(), doc.range(*s)))
        .collect()
}
