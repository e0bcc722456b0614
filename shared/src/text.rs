//! Positions in text, for error messages that name a line and a column.

/// The 1-based line and column (in characters) of byte `offset` of `text`. An offset past
/// the end, or inside a character, counts as the end of `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    (
        before.matches('\n').count() + 1,
        before[line_start..].chars().count() + 1,
    )
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn lines_and_columns_count_from_one_in_characters() {
        let text = "a = 1\nbé = 2\n\nc";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 4), (1, 5));
        // The newline itself ends its line; the next byte starts the next one.
        assert_eq!(line_col(text, 5), (1, 6));
        assert_eq!(line_col(text, 6), (2, 1));
        // "é" is two bytes and one column.
        assert_eq!(line_col(text, 9), (2, 3));
        assert_eq!(line_col(text, 14), (3, 1));
        assert_eq!(line_col(text, 15), (4, 1));
    }

    #[test]
    fn an_offset_past_the_end_or_inside_a_character_is_the_end() {
        let text = "x\né";
        assert_eq!(line_col(text, 100), (2, 2));
        assert_eq!(line_col(text, 3), (2, 2));
        assert_eq!(line_col("", 0), (1, 1));
    }
}
