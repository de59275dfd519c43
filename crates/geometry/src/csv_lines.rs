//! Line numbers of CSV records as an editor counts them.
//!
//! The csv crate's `Position::line` does not count the blank lines it skips: a record after
//! two blank lines was reported two lines early (csv 1.4). Its byte offset is where the reader
//! began the record, before the line ends, blank lines and comment lines it then skipped.
//! Messages that name a line take it from the first byte of the record itself.

/// Where each line of a text starts.
#[derive(Debug, Clone)]
pub struct LineIndex<'a> {
    text: &'a [u8],
    comment: Option<u8>,
    starts: Vec<u64>,
}

impl<'a> LineIndex<'a> {
    /// Index the lines of `text` (ends of line `\n` or `\r\n`) read with `comment` as the
    /// reader's comment character.
    pub fn new(text: &'a [u8], comment: Option<u8>) -> Self {
        let mut starts = vec![0];
        starts.extend(
            text.iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .map(|(i, _)| i as u64 + 1),
        );
        Self {
            text,
            comment,
            starts,
        }
    }

    /// 1-based line of the byte at `offset`.
    pub fn line_of(&self, offset: u64) -> u64 {
        self.starts.partition_point(|s| *s <= offset) as u64
    }

    /// 1-based line where a record (or a reader error) starts: the reader's position moved
    /// past line ends and whole comment lines; 0 when the reader gives no position.
    pub fn line(&self, position: Option<&csv::Position>) -> u64 {
        let Some(p) = position else { return 0 };
        let mut i = p.byte() as usize;
        let n = self.text.len();
        let at_line_start = |i: usize| i == 0 || self.text[i - 1] == b'\n';
        while i < n {
            match self.text[i] {
                b'\r' | b'\n' => i += 1,
                c if Some(c) == self.comment && at_line_start(i) => {
                    while i < n && self.text[i] != b'\n' {
                        i += 1;
                    }
                }
                _ => break,
            }
        }
        self.line_of(i.min(n.saturating_sub(1)) as u64)
    }
}

/// `text` with every line that holds no value emptied: a line of spaces, tabs and commas only
/// (a spreadsheet writes `,,,` for a row it saved without cells, often several at the end of an
/// export). Its line end stays, so line numbers do not move; the csv reader then skips it as
/// it skips an empty line.
pub fn blank_empty_rows(text: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(text.len());
    for line in text.split_inclusive(|b| *b == b'\n') {
        let body = line.strip_suffix(b"\n").unwrap_or(line);
        let body = body.strip_suffix(b"\r").unwrap_or(body);
        if !body.is_empty() && body.iter().all(|b| matches!(b, b' ' | b'\t' | b',')) {
            out.extend_from_slice(&line[body.len()..]);
        } else {
            out.extend_from_slice(line);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_without_values_are_emptied_and_keep_their_line_ends() {
        let text = b"a,b\r\n1,2\n,,\r\n \t\n, ,\n3,\n\"\",\n,,";
        let out = blank_empty_rows(text);
        assert_eq!(out, b"a,b\r\n1,2\n\r\n\n\n3,\n\"\",\n".to_vec());
        // the records that are left keep their lines
        let index = LineIndex::new(&out, None);
        let mut rdr = csv::ReaderBuilder::new()
            .flexible(true)
            .from_reader(&out[..]);
        let lines: Vec<u64> = rdr
            .records()
            .map(|r| index.line(r.unwrap().position()))
            .collect();
        assert_eq!(lines, [2, 6, 7]);
    }

    #[test]
    fn records_after_blank_and_comment_lines_get_the_editors_line() {
        let text = b"a,b\r\n1,2\n\n\n# note\n3,4\n5,6";
        let index = LineIndex::new(text, Some(b'#'));
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_reader(&text[..]);
        let lines: Vec<u64> = rdr
            .records()
            .map(|r| index.line(r.unwrap().position()))
            .collect();
        assert_eq!(lines, [2, 6, 7]);
        assert_eq!(index.line(None), 0);
    }
}
