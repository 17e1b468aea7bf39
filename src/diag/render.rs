//! The one place diagnostics become text: rustc-style for people (through
//! codespan-reporting) and JSON lines for tools.
//!
//! Very long source lines (a 10 MB line of minified garbage) are cut to a
//! window around the labelled bytes, so an error never prints megabytes; the
//! line and column numbers shown stay those of the real file.

use std::collections::BTreeMap;
use std::ops::Range;

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label as CsLabel, LabelStyle};
use codespan_reporting::files::{Error as FilesError, Files};
use codespan_reporting::term::{self, termcolor};

use super::{Diagnostic, Severity};
use crate::span::{FileId, SourceMap};

/// Lines longer than this are shown as a window around the label.
const LONG_LINE: usize = 240;
/// Bytes of context kept on each side of a label on a long line.
const WINDOW_CONTEXT: usize = 60;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorMode {
    Never,
    Always,
}

/// How diagnostics are printed: `--message-format` and `--color`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Human(ColorMode),
    Json,
}

/// Render diagnostics in `format`: rustc-style or JSON lines.
pub fn render(sources: &SourceMap, diagnostics: &[Diagnostic], format: Format) -> String {
    match format {
        Format::Human(color) => render_human(sources, diagnostics, color),
        Format::Json => render_json(sources, diagnostics),
    }
}

/// Render diagnostics rustc-style, one after another.
pub fn render_human(sources: &SourceMap, diagnostics: &[Diagnostic], color: ColorMode) -> String {
    let mut buffer = match color {
        ColorMode::Always => termcolor::Buffer::ansi(),
        ColorMode::Never => termcolor::Buffer::no_color(),
    };
    let config = term::Config::default();
    for diagnostic in diagnostics {
        let view = View::new(sources, diagnostic);
        let cs = view.to_codespan(diagnostic);
        if term::emit(&mut buffer, &config, &view, &cs).is_err() {
            // A label the renderer cannot place: fall back to the plain message.
            let fallback = format!(
                "{}[{}]: {}\n",
                diagnostic.severity.as_str(),
                diagnostic.code,
                diagnostic.message
            );
            let _ = std::io::Write::write_all(&mut buffer, fallback.as_bytes());
        }
    }
    String::from_utf8_lossy(buffer.as_slice()).into_owned()
}

/// One JSON object per diagnostic per line, with one-based lines and columns.
pub fn render_json(sources: &SourceMap, diagnostics: &[Diagnostic]) -> String {
    let mut out = String::new();
    for diagnostic in diagnostics {
        let position = |span: crate::span::Span| {
            let file = sources.get(span.file);
            let (line, column) = file.map(|f| f.line_col(span.start as usize)).unwrap_or((1, 1));
            let (end_line, end_column) = file.map(|f| f.line_col(span.end as usize)).unwrap_or((1, 1));
            serde_json::json!({
                "file": file.map(|f| f.name.as_str()).unwrap_or("<unknown>"),
                "byte_start": span.start,
                "byte_end": span.end,
                "line": line,
                "column": column,
                "end_line": end_line,
                "end_column": end_column,
            })
        };
        let labels: Vec<serde_json::Value> = diagnostic
            .labels
            .iter()
            .map(|label| {
                let mut value = position(label.span);
                value["message"] = label.message.clone().into();
                value["primary"] = label.primary.into();
                value
            })
            .collect();
        let mut object = serde_json::json!({
            "severity": diagnostic.severity.as_str(),
            "code": diagnostic.code,
            "message": diagnostic.message,
            "labels": labels,
            "help": diagnostic.help,
            "notes": diagnostic.notes,
            "rendered": render_human(sources, std::slice::from_ref(diagnostic), ColorMode::Never),
        });
        if let Some(span) = diagnostic.primary_span() {
            let p = position(span);
            for key in ["file", "line", "column", "end_line", "end_column"] {
                object[key] = p[key].clone();
            }
        }
        out.push_str(&object.to_string());
        out.push('\n');
    }
    out
}

/// What codespan sees of one file: either the file itself or, when a labelled
/// line is very long, only the labelled lines cut to windows.
struct FileView {
    name: String,
    text: String,
    /// Per view line: (start byte in view, original zero-based line, original
    /// byte where the view line's real content starts, bytes of "…" prefix).
    lines: Vec<ViewLine>,
    /// Whether `text` is the real file (then `lines` is unused).
    whole: bool,
    original: Option<usize>,
}

struct ViewLine {
    view_start: usize,
    view_end: usize,
    line: usize,
    /// The parts of the original line shown, in order, with "…" between.
    pieces: Vec<Piece>,
}

/// Original bytes `original` shown at view byte `view_start`.
struct Piece {
    original: Range<usize>,
    view_start: usize,
}

impl ViewLine {
    /// The view byte showing original byte `byte` of this line.
    fn to_view(&self, byte: usize) -> usize {
        for piece in &self.pieces {
            if byte <= piece.original.end {
                let offset = byte.saturating_sub(piece.original.start);
                return (piece.view_start + offset).min(self.view_end);
            }
        }
        self.view_end
    }

    /// The original byte shown at view byte `view`.
    fn to_original(&self, view: usize) -> usize {
        let mut last = self.pieces.first().map(|p| p.original.start).unwrap_or(0);
        for piece in &self.pieces {
            if view < piece.view_start {
                return last;
            }
            let len = piece.original.len();
            if view <= piece.view_start + len {
                return piece.original.start + (view - piece.view_start);
            }
            last = piece.original.end;
        }
        last
    }
}

struct View<'a> {
    sources: &'a SourceMap,
    files: BTreeMap<FileId, FileView>,
    /// Original (file, byte) → view byte, for the labels of this diagnostic.
    mapped: BTreeMap<(FileId, u32), usize>,
}

impl<'a> View<'a> {
    fn new(sources: &'a SourceMap, diagnostic: &Diagnostic) -> View<'a> {
        let mut view = View {
            sources,
            files: BTreeMap::new(),
            mapped: BTreeMap::new(),
        };
        let mut by_file: BTreeMap<FileId, Vec<Range<usize>>> = BTreeMap::new();
        for label in &diagnostic.labels {
            by_file.entry(label.span.file).or_default().push(label.span.range());
        }
        for (file_id, ranges) in by_file {
            let Some(file) = sources.get(file_id) else {
                continue;
            };
            // Any long line a label touches, its ends or the lines between.
            let long = ranges.iter().any(|r| {
                let (a, b) = (file.line_index(r.start), file.line_index(r.end.min(file.text.len())));
                (a..=b).any(|line| file.line_range(line).len() > LONG_LINE)
            });
            if !long {
                for r in &ranges {
                    view.mapped
                        .insert((file_id, r.start as u32), r.start.min(file.text.len()));
                    view.mapped.insert((file_id, r.end as u32), r.end.min(file.text.len()));
                }
                view.files.insert(
                    file_id,
                    FileView {
                        name: file.name.clone(),
                        text: String::new(),
                        lines: Vec::new(),
                        whole: true,
                        original: None,
                    },
                );
                continue;
            }
            // The windows each touched line needs: one around every labelled
            // byte, merged where they overlap, so a label spanning a huge line
            // shows both of its ends and an ellipsis between.
            let mut points: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
            for r in &ranges {
                for byte in [r.start, r.end] {
                    let byte = byte.min(file.text.len());
                    points.entry(file.line_index(byte)).or_default().push(byte);
                }
            }
            let mut text = String::new();
            let mut lines = Vec::new();
            for (&line, bytes) in &mut points {
                let line_range = file.line_range(line);
                bytes.sort_unstable();
                let mut spans: Vec<Range<usize>> = Vec::new();
                for &b in bytes.iter() {
                    let lo = floor_char(&file.text, b.saturating_sub(WINDOW_CONTEXT).max(line_range.start));
                    let hi = floor_char(&file.text, (b + WINDOW_CONTEXT).min(line_range.end));
                    match spans.last_mut() {
                        Some(last) if lo <= last.end => last.end = last.end.max(hi),
                        _ => spans.push(lo..hi),
                    }
                }
                let view_start = text.len();
                let mut pieces = Vec::new();
                for (i, span) in spans.iter().enumerate() {
                    if span.start > line_range.start && (i == 0 || span.start > spans[i - 1].end) {
                        text.push('…');
                    }
                    pieces.push(Piece {
                        original: span.clone(),
                        view_start: text.len(),
                    });
                    text.push_str(&file.text[span.clone()]);
                }
                if spans.last().is_some_and(|s| s.end < line_range.end) {
                    text.push('…');
                }
                let view_end = text.len();
                let vl = ViewLine {
                    view_start,
                    view_end,
                    line,
                    pieces,
                };
                for &b in bytes.iter() {
                    view.mapped.insert((file_id, b as u32), vl.to_view(b));
                }
                lines.push(vl);
                text.push('\n');
            }
            for r in &ranges {
                for byte in [r.start, r.end] {
                    if byte > file.text.len() {
                        let clamped = view.mapped.get(&(file_id, file.text.len() as u32)).copied();
                        if let Some(v) = clamped {
                            view.mapped.insert((file_id, byte as u32), v);
                        }
                    }
                }
            }
            view.files.insert(
                file_id,
                FileView {
                    name: file.name.clone(),
                    text,
                    lines,
                    whole: false,
                    original: Some(file_id.0 as usize),
                },
            );
        }
        view
    }

    fn map(&self, file: FileId, byte: u32) -> usize {
        self.mapped.get(&(file, byte)).copied().unwrap_or(0)
    }

    fn to_codespan(&self, diagnostic: &Diagnostic) -> CsDiagnostic<FileId> {
        let severity = match diagnostic.severity {
            Severity::Error => codespan_reporting::diagnostic::Severity::Error,
            Severity::Warning => codespan_reporting::diagnostic::Severity::Warning,
            Severity::Note => codespan_reporting::diagnostic::Severity::Note,
        };
        let labels = diagnostic
            .labels
            .iter()
            .filter(|l| self.files.contains_key(&l.span.file))
            .map(|l| {
                let style = if l.primary {
                    LabelStyle::Primary
                } else {
                    LabelStyle::Secondary
                };
                let range = self.map(l.span.file, l.span.start)..self.map(l.span.file, l.span.end);
                CsLabel::new(style, l.span.file, range).with_message(l.message.clone())
            })
            .collect();
        let mut notes: Vec<String> = diagnostic.notes.iter().map(|n| format!("note: {n}")).collect();
        if let Some(help) = &diagnostic.help {
            notes.push(format!("help: {help}"));
        }
        CsDiagnostic::new(severity)
            .with_code(diagnostic.code)
            .with_message(diagnostic.message.clone())
            .with_labels(labels)
            .with_notes(notes)
    }

    fn file(&self, id: FileId) -> Result<&FileView, FilesError> {
        self.files.get(&id).ok_or(FilesError::FileMissing)
    }

    fn text(&self, id: FileId) -> Result<&str, FilesError> {
        let view = self.file(id)?;
        if view.whole {
            Ok(self.sources.get(id).map(|f| f.text.as_str()).unwrap_or(""))
        } else {
            Ok(&view.text)
        }
    }
}

fn floor_char(text: &str, mut byte: usize) -> usize {
    byte = byte.min(text.len());
    while !text.is_char_boundary(byte) {
        byte -= 1;
    }
    byte
}

impl<'a> Files<'a> for View<'_> {
    type FileId = FileId;
    type Name = String;
    type Source = &'a str;

    fn name(&'a self, id: FileId) -> Result<String, FilesError> {
        Ok(self.file(id)?.name.clone())
    }

    fn source(&'a self, id: FileId) -> Result<&'a str, FilesError> {
        self.text(id)
    }

    fn line_index(&'a self, id: FileId, byte_index: usize) -> Result<usize, FilesError> {
        let view = self.file(id)?;
        if view.whole {
            let file = self.sources.get(id).ok_or(FilesError::FileMissing)?;
            return Ok(file.line_index(byte_index));
        }
        Ok(view.lines.iter().rposition(|l| l.view_start <= byte_index).unwrap_or(0))
    }

    fn line_number(&'a self, id: FileId, line_index: usize) -> Result<usize, FilesError> {
        let view = self.file(id)?;
        if view.whole {
            return Ok(line_index + 1);
        }
        Ok(view.lines.get(line_index).map(|l| l.line + 1).unwrap_or(1))
    }

    fn column_number(&'a self, id: FileId, line_index: usize, byte_index: usize) -> Result<usize, FilesError> {
        let view = self.file(id)?;
        if view.whole {
            let file = self.sources.get(id).ok_or(FilesError::FileMissing)?;
            return Ok(file.line_col(byte_index).1);
        }
        let (Some(line), Some(index)) = (view.lines.get(line_index), view.original) else {
            return Ok(1);
        };
        let file = self.sources.get(FileId(index as u32)).ok_or(FilesError::FileMissing)?;
        let original = line.to_original(byte_index);
        Ok(file.line_col(floor_char(&file.text, original)).1)
    }

    fn line_range(&'a self, id: FileId, line_index: usize) -> Result<Range<usize>, FilesError> {
        let view = self.file(id)?;
        if view.whole {
            let file = self.sources.get(id).ok_or(FilesError::FileMissing)?;
            if line_index >= file.line_count() {
                return Err(FilesError::LineTooLarge {
                    given: line_index,
                    max: file.line_count(),
                });
            }
            let r = file.line_range(line_index);
            // Include the newline so codespan can place end-of-line carets.
            let end = (r.end + 1).min(file.text.len());
            return Ok(r.start..end.max(r.end));
        }
        view.lines
            .get(line_index)
            .map(|l| l.view_start..(l.view_end + 1).min(view.text.len()))
            .ok_or(FilesError::LineTooLarge {
                given: line_index,
                max: view.lines.len(),
            })
    }
}
