//! ASCII maps: block maps (`#` walls fill tiles) and thin-wall maps (`+--+`
//! corners, `--` and `|` walls between tiles), validated glyph by glyph.

use crate::diag::Diagnostic;
use crate::span::{FileId, Span};
use crate::spec::{Colour, DoorState, Object, ObjectKind, Point, Segment, Tile};
use crate::syntax::ast::TextBlock;

/// A validated map in tile coordinates (x right, y down).
pub struct MapOut {
    pub width: u32,
    pub height: u32,
    /// Block maps: one string per row of `#` and `.`; thin maps: none.
    pub rows: Vec<String>,
    pub segments: Vec<Segment>,
    /// `S` and `G` tiles with their glyph spans, in reading order.
    pub starts: Vec<(Tile, Span)>,
    pub goals: Vec<(Tile, Span)>,
    /// Objects drawn as glyphs (block maps), with their glyph spans, in reading order.
    pub objects: Vec<(Object, Span)>,
}

/// A line of a thin map: its characters with byte offsets, where it starts, its text.
type Line<'a> = (Vec<(usize, char)>, u32, &'a str);

const BLOCK_GLYPHS: &str = "`#` (wall), `.` (free), `S` (start), `G` (goal), or an object: `K` key, `D` locked door, \
     `d` closed door, `_` open door, `O` ball, `$` box, `T` target, `*` box on a target, `L` lava";

/// The objects a block-map glyph draws: keys and doors are yellow and balls
/// blue (MiniGrid's defaults); other colours are `objects:` entries.
pub fn glyph_objects(c: char) -> &'static [fn() -> ObjectKind] {
    fn key() -> ObjectKind {
        ObjectKind::Key { colour: Colour::Yellow }
    }
    fn locked() -> ObjectKind {
        ObjectKind::Door {
            colour: Colour::Yellow,
            state: DoorState::Locked,
        }
    }
    fn closed() -> ObjectKind {
        ObjectKind::Door {
            colour: Colour::Yellow,
            state: DoorState::Closed,
        }
    }
    fn open() -> ObjectKind {
        ObjectKind::Door {
            colour: Colour::Yellow,
            state: DoorState::Open,
        }
    }
    fn ball() -> ObjectKind {
        ObjectKind::Ball { colour: Colour::Blue }
    }
    fn boxed() -> ObjectKind {
        ObjectKind::Box
    }
    fn target() -> ObjectKind {
        ObjectKind::Target
    }
    fn lava() -> ObjectKind {
        ObjectKind::Lava
    }
    match c {
        'K' => &[key],
        'D' => &[locked],
        'd' => &[closed],
        '_' => &[open],
        'O' => &[ball],
        '$' => &[boxed],
        'T' => &[target],
        '*' => &[target, boxed],
        'L' => &[lava],
        _ => &[],
    }
}

fn glyph_span(file: FileId, offset: u32, byte: usize, c: char) -> Span {
    let start = offset as usize + byte;
    Span::new(file, start, start + c.len_utf8())
}

fn line_span(file: FileId, offset: u32, text: &str) -> Span {
    Span::new(file, offset as usize, offset as usize + text.len().max(1))
}

/// Check a block map; errors go to `out`.
pub fn block_map(
    name: &str,
    file: FileId,
    block: &TextBlock,
    whole: Span,
    out: &mut Vec<Diagnostic>,
) -> Option<MapOut> {
    let lines: Vec<(&str, u32)> = block.lines.iter().map(|l| (l.text.trim_end(), l.offset)).collect();
    if lines.iter().all(|(l, _)| l.is_empty()) {
        out.push(
            Diagnostic::error("E0304", format!("map `{name}` is empty"))
                .at(whole, "no rows")
                .help("draw the maze row by row with `#` walls and `.` free tiles"),
        );
        return None;
    }
    let errors_before = out.len();
    // The most common row length is "the others".
    let mut lengths: Vec<usize> = lines.iter().map(|(l, _)| l.chars().count()).collect();
    lengths.sort_unstable();
    let mut width = 0;
    let mut best = 0;
    let mut i = 0;
    while i < lengths.len() {
        let j = lengths[i..].iter().take_while(|&&n| n == lengths[i]).count();
        if j > best || (j == best && lengths[i] > width) {
            best = j;
            width = lengths[i];
        }
        i += j;
    }
    let mut rows = Vec::with_capacity(lines.len());
    let mut starts = Vec::new();
    let mut goals = Vec::new();
    let mut objects = Vec::new();
    let mut free = 0usize;
    for (r, (text, offset)) in lines.iter().enumerate() {
        let n = text.chars().count();
        if n != width {
            out.push(
                Diagnostic::error(
                    "E0301",
                    format!("row {} of map `{name}` has {n} cells, the others have {width}", r + 1),
                )
                .at(line_span(file, *offset, text), format!("{n} cells"))
                .help("every row of a block map must be the same width; pad with `#` or `.`"),
            );
        }
        let mut row = String::with_capacity(n);
        for (c, (byte, ch)) in text.char_indices().enumerate() {
            let span = glyph_span(file, *offset, byte, ch);
            let at = Tile {
                col: c as u32,
                row: r as u32,
            };
            match ch {
                '#' => row.push('#'),
                '.' => {
                    free += 1;
                    row.push('.');
                }
                'S' => {
                    free += 1;
                    starts.push((at, span));
                    row.push('.');
                }
                'G' => {
                    free += 1;
                    goals.push((at, span));
                    row.push('.');
                }
                c if !glyph_objects(c).is_empty() => {
                    free += 1;
                    for kind in glyph_objects(c) {
                        objects.push((Object { kind: kind(), at }, span));
                    }
                    row.push('.');
                }
                other => {
                    let shown = show(other);
                    out.push(
                        Diagnostic::error(
                            "E0302",
                            format!(
                                "unknown glyph {shown} in map `{name}` at row {}, column {}",
                                r + 1,
                                c + 1
                            ),
                        )
                        .at(span, format!("expected {BLOCK_GLYPHS}"))
                        .maybe_help(
                            (other == ' ')
                                .then(|| "free tiles are `.`; spaces are not allowed inside a row".to_string()),
                        ),
                    );
                    row.push('#');
                }
            }
        }
        rows.push(row);
    }
    if free == 0 && out.len() == errors_before {
        out.push(
            Diagnostic::error("E0303", format!("map `{name}` has no free tile"))
                .at(whole, "every tile is a wall")
                .help("mark free tiles with `.`"),
        );
    }
    if out.len() > errors_before {
        return None;
    }
    Some(MapOut {
        width: width as u32,
        height: rows.len() as u32,
        rows,
        segments: Vec::new(),
        starts,
        goals,
        objects,
    })
}

/// Check a thin-wall map:
///
/// ```text
/// +--+--+
/// |S    |
/// +  +--+
/// |    G|
/// +--+--+
/// ```
///
/// Even lines hold corners `+` every third column with `--` (wall) or two
/// spaces (open) between; odd lines hold `|` (wall) or a space at the corner
/// columns and two-character cells between, blank or holding `S`/`G`.
pub fn thin_map(name: &str, file: FileId, block: &TextBlock, whole: Span, out: &mut Vec<Diagnostic>) -> Option<MapOut> {
    let lines: Vec<Line> = block
        .lines
        .iter()
        .map(|l| (l.text.trim_end().char_indices().collect(), l.offset, l.text.trim_end()))
        .collect();
    let errors_before = out.len();
    if lines.len() < 3 || lines.len() % 2 == 0 {
        out.push(
            Diagnostic::error(
                "E0306",
                format!(
                    "thin-wall map `{name}` has {} line(s); it needs an odd number, at least 3",
                    lines.len()
                ),
            )
            .at(whole, "corner lines `+--+` must surround every line of cells `|  |`")
            .help("start and end with a corner line such as `+--+--+`"),
        );
        return None;
    }
    // Width from the first corner line.
    let first = &lines[0].0;
    if first.len() < 4 || (first.len() - 1) % 3 != 0 {
        out.push(
            Diagnostic::error(
                "E0305",
                format!(
                    "the first line of thin-wall map `{name}` is {} characters wide",
                    first.len()
                ),
            )
            .at(
                line_span(file, lines[0].1, lines[0].2),
                "expected `+` followed by `--+` or `  +` per cell",
            )
            .help("each cell is three characters wide: a corner `+` and two wall characters"),
        );
        return None;
    }
    let width = (first.len() - 1) / 3;
    let height = lines.len() / 2;
    let mut segments = Vec::new();
    let mut starts = Vec::new();
    let mut goals = Vec::new();
    for (r, (chars, offset, text)) in lines.iter().enumerate() {
        if chars.len() > 3 * width + 1 {
            let (byte, ch) = chars[3 * width + 1];
            let end = offset + text.len() as u32;
            out.push(
                Diagnostic::error(
                    "E0305",
                    format!(
                        "line {} of thin-wall map `{name}` is longer than the maze ({width} cells wide)",
                        r + 1
                    ),
                )
                .at(
                    Span::new(file, (*offset as usize) + byte, end as usize).to(glyph_span(file, *offset, byte, ch)),
                    "beyond the last corner",
                )
                .help("every line must end at the last corner column"),
            );
            continue;
        }
        let at = |c: usize| chars.get(c).copied().map(|(_, ch)| ch).unwrap_or(' ');
        let span_at = |c: usize| match chars.get(c) {
            Some(&(byte, ch)) => glyph_span(file, *offset, byte, ch),
            None => Span::new(file, (*offset as usize) + text.len(), (*offset as usize) + text.len()),
        };
        let y = (r / 2) as f64;
        if r % 2 == 0 {
            // Corner line: `+` at 3k, `--` or `  ` between.
            let y = (r / 2) as f64;
            for k in 0..=width {
                let c = 3 * k;
                if at(c) != '+' {
                    out.push(
                        Diagnostic::error(
                            "E0305",
                            format!(
                                "corner `+` expected in thin-wall map `{name}` at map line {}, column {}",
                                r + 1,
                                c + 1
                            ),
                        )
                        .at(span_at(c), format!("found {}", show(at(c))))
                        .help("corners sit every third column on the lines between cells"),
                    );
                }
                if k < width {
                    let pair = (at(c + 1), at(c + 2));
                    match pair {
                        ('-', '-') => segments.push(Segment {
                            from: Point { x: k as f64, y },
                            to: Point { x: k as f64 + 1.0, y },
                        }),
                        (' ', ' ') => {}
                        _ => out.push(
                            Diagnostic::error(
                                "E0306",
                                format!(
                                    "broken wall in thin-wall map `{name}` at map line {}, column {}",
                                    r + 1,
                                    c + 2
                                ),
                            )
                            .at(
                                span_at(c + 1).to(span_at(c + 2)),
                                "expected `--` (a wall) or two spaces (open)",
                            )
                            .help("a horizontal wall spans the whole edge between two corners"),
                        ),
                    }
                }
            }
        } else {
            // Cell line: `|` or space at 3k, two-character cells between.
            for k in 0..=width {
                let c = 3 * k;
                match at(c) {
                    '|' => segments.push(Segment {
                        from: Point { x: k as f64, y },
                        to: Point {
                            x: k as f64,
                            y: y + 1.0,
                        },
                    }),
                    ' ' => {}
                    other => out.push(
                        Diagnostic::error(
                            "E0305",
                            format!(
                                "misplaced {} in thin-wall map `{name}` at map line {}, column {}",
                                show(other),
                                r + 1,
                                c + 1
                            ),
                        )
                        .at(span_at(c), "expected `|` (a wall) or a space at a corner column")
                        .help("vertical walls sit every third column, under the corners"),
                    ),
                }
                if k < width {
                    for c in [c + 1, c + 2] {
                        let at_point = Tile {
                            col: k as u32,
                            row: (r / 2) as u32,
                        };
                        match at(c) {
                            ' ' => {}
                            'S' => starts.push((at_point, span_at(c))),
                            'G' => goals.push((at_point, span_at(c))),
                            other @ ('|' | '+' | '-') => out.push(
                                Diagnostic::error(
                                    "E0305",
                                    format!(
                                        "misplaced {} in thin-wall map `{name}` at map line {}, column {}",
                                        show(other),
                                        r + 1,
                                        c + 1
                                    ),
                                )
                                .at(span_at(c), "this is inside a cell")
                                .help("walls and corners sit every third column; cells are the two columns between"),
                            ),
                            other => out.push(
                                Diagnostic::error(
                                    "E0302",
                                    format!(
                                        "unknown glyph {} in thin-wall map `{name}` at map line {}, column {}",
                                        show(other),
                                        r + 1,
                                        c + 1
                                    ),
                                )
                                .at(span_at(c), "expected a space, `S` (start) or `G` (goal) inside a cell"),
                            ),
                        }
                    }
                }
            }
        }
    }
    if out.len() > errors_before {
        return None;
    }
    Some(MapOut {
        width: width as u32,
        height: height as u32,
        rows: Vec::new(),
        segments: merge(segments),
        starts,
        goals,
        objects: Vec::new(),
    })
}

fn show(c: char) -> String {
    if c == ' ' {
        "` ` (a space)".into()
    } else {
        format!("`{}`", c.escape_default())
    }
}

/// Join collinear unit walls that touch into longer segments.
fn merge(mut segments: Vec<Segment>) -> Vec<Segment> {
    let horizontal = |s: &Segment| s.from.y == s.to.y;
    segments.sort_by(|a, b| {
        let key = |s: &Segment| {
            if horizontal(s) {
                (0, s.from.y, s.from.x)
            } else {
                (1, s.from.x, s.from.y)
            }
        };
        let (ka, kb) = (key(a), key(b));
        ka.partial_cmp(&kb).unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut out: Vec<Segment> = Vec::with_capacity(segments.len());
    for s in segments {
        if let Some(last) = out.last_mut() {
            let same_line = horizontal(last) == horizontal(&s)
                && if horizontal(&s) {
                    last.from.y == s.from.y
                } else {
                    last.from.x == s.from.x
                };
            if same_line && last.to == s.from {
                last.to = s.to;
                continue;
            }
        }
        out.push(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::ast::TextLine;

    fn block(lines: &[&str]) -> TextBlock {
        let mut offset = 0;
        TextBlock {
            lines: lines
                .iter()
                .map(|l| {
                    let line = TextLine {
                        text: l.to_string(),
                        offset,
                    };
                    offset += l.len() as u32 + 1;
                    line
                })
                .collect(),
        }
    }

    #[test]
    fn thin_map_lowers_to_merged_segments() {
        let b = block(&["+--+--+", "|S    |", "+  +--+", "|    G|", "+--+--+"]);
        let mut diags = Vec::new();
        let map = thin_map("t", FileId(0), &b, Span::new(FileId(0), 0, 1), &mut diags).expect("valid map");
        assert!(diags.is_empty());
        assert_eq!((map.width, map.height), (2, 2));
        // Top and bottom runs are merged into one segment each.
        let top = Segment {
            from: Point { x: 0.0, y: 0.0 },
            to: Point { x: 2.0, y: 0.0 },
        };
        assert!(map.segments.contains(&top), "{:?}", map.segments);
        let middle = Segment {
            from: Point { x: 1.0, y: 1.0 },
            to: Point { x: 2.0, y: 1.0 },
        };
        assert!(map.segments.contains(&middle));
        let left = Segment {
            from: Point { x: 0.0, y: 0.0 },
            to: Point { x: 0.0, y: 2.0 },
        };
        assert!(map.segments.contains(&left));
        assert_eq!(map.starts[0].0, Tile { col: 0, row: 0 });
        assert_eq!(map.goals[0].0, Tile { col: 1, row: 1 });
    }

    #[test]
    fn block_map_reports_every_ragged_row_and_glyph() {
        let b = block(&["#####", "#S..#", "#..#", "#.x.#", "#####"]);
        let mut diags = Vec::new();
        assert!(block_map("m", FileId(0), &b, Span::new(FileId(0), 0, 1), &mut diags).is_none());
        let codes: Vec<&str> = diags.iter().map(|d| d.code).collect();
        assert_eq!(codes, ["E0301", "E0302"]);
        assert!(diags[0]
            .message
            .contains("row 3 of map `m` has 4 cells, the others have 5"));
    }
}
