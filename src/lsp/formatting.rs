//! `textDocument/formatting`: the whole document through `skillc fmt` at its default width
//! (the request's options carry no line width). A document with syntax errors is not
//! formatted (the result is null), as `skillc fmt` refuses to write it.

use lsp_server::ResponseError;
use lsp_types::{DocumentFormattingParams, Range, TextEdit};

use super::Server;

/// Handles the request.
pub(crate) fn formatting(server: &Server, p: DocumentFormattingParams) -> Result<Option<Vec<TextEdit>>, ResponseError> {
    let doc = server.doc(&p.text_document.uri)?;
    let Ok(out) = crate::fmt::format(&doc.text) else { return Ok(None) };
    if out == doc.text {
        return Ok(Some(Vec::new()));
    }
    let range = Range::new(doc.lines.position(&doc.text, 0), doc.lines.position(&doc.text, doc.text.len()));
    Ok(Some(vec![TextEdit { range, new_text: out }]))
}
