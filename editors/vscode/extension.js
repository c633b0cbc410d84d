// The VS Code client of `gear lsp`: starts the server on stdio for .gear documents.
'use strict';

const vscode = require('vscode');
const { LanguageClient, TransportKind } = require('vscode-languageclient/node');

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration('gear');
  const command = config.get('server.path', 'gear');
  const args = [...config.get('server.extraArgs', []), 'lsp'];
  const serverOptions = {
    run: { command, args, transport: TransportKind.stdio },
    debug: { command, args, transport: TransportKind.stdio },
  };
  const clientOptions = {
    documentSelector: [
      { scheme: 'file', language: 'gear' },
      { scheme: 'untitled', language: 'gear' },
    ],
  };
  client = new LanguageClient('gear', 'gear language server', serverOptions, clientOptions);
  context.subscriptions.push(client);
  return client.start().catch((err) => {
    vscode.window.showErrorMessage(
      `gear: could not start \`${command} lsp\` (${err.message}). Install gear (cargo install --path .) or set gear.server.path.`,
    );
  });
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
