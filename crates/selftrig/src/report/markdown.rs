//! Markdown tables (GitHub's pipe tables), as `selftrig reproduce` writes them.

/// A cell's text with `|` escaped as `\|`, so that it cannot end the cell.
pub fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// A titled table: `**title**`, a header row with an empty corner and the column names, then
/// one row per `(label, cells)`; the label column is left-aligned, the others right-aligned.
pub fn table(title: &str, head: &[String], rows: &[(String, Vec<String>)]) -> String {
    let mut out = format!("**{title}**\n\n|  |");
    for h in head {
        out += &format!(" {} |", cell(h));
    }
    out += "\n|---|";
    out += &"---:|".repeat(head.len());
    out.push('\n');
    for (label, cells) in rows {
        out += &format!("| {} |", cell(label));
        for c in cells {
            out += &format!(" {} |", cell(c));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn pipes_in_names_are_escaped() {
        let t = super::table("T", &["a|b".to_string()], &[("J".to_string(), vec!["1".to_string()])]);
        assert_eq!(t, "**T**\n\n|  | a\\|b |\n|---|---:|\n| J | 1 |\n");
    }
}
