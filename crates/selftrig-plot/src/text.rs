//! The embedded font, text measurement and XML escaping.

use std::sync::OnceLock;

/// DejaVu Sans (Bitstream Vera licence, see `fonts/LICENSE-DejaVu.txt`), embedded so that the
/// PNG output and the text layout do not depend on the fonts installed on the machine.
pub(crate) static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// The family name of [`FONT`], first in the SVG `font-family` list.
pub(crate) const FONT_FAMILY: &str = "DejaVu Sans";

/// The `font-family` attribute written into the SVG: the embedded font first, then fonts of
/// similar width for viewers that do not have DejaVu Sans.
pub(crate) const FONT_FAMILY_LIST: &str = "'DejaVu Sans', Verdana, Arial, Helvetica, sans-serif";

struct Metrics {
    units_per_em: f64,
    /// Advances of the printable ASCII characters, in font units.
    ascii: [u16; 95],
    face: ttf_parser::Face<'static>,
}

fn metrics() -> Option<&'static Metrics> {
    static METRICS: OnceLock<Option<Metrics>> = OnceLock::new();
    METRICS
        .get_or_init(|| {
            let face = ttf_parser::Face::parse(FONT, 0).ok()?;
            let mut ascii = [0u16; 95];
            for (i, a) in ascii.iter_mut().enumerate() {
                let c = char::from(b' ' + i as u8);
                *a = advance(&face, c).unwrap_or(0);
            }
            Some(Metrics { units_per_em: f64::from(face.units_per_em()), ascii, face })
        })
        .as_ref()
}

fn advance(face: &ttf_parser::Face<'_>, c: char) -> Option<u16> {
    face.glyph_hor_advance(face.glyph_index(c)?)
}

/// Width of `s` set in the embedded font at `size` px (sum of advances; kerning ignored, which
/// is within a few per cent for labels).
pub(crate) fn width(s: &str, size: f64) -> f64 {
    let Some(m) = metrics() else {
        return 0.6 * size * s.chars().count() as f64;
    };
    let units: f64 = s
        .chars()
        .map(|c| {
            let code = c as u32;
            let a = if (32..127).contains(&code) { m.ascii[(code - 32) as usize] } else { advance(&m.face, c).unwrap_or((m.units_per_em * 0.6) as u16) };
            f64::from(a)
        })
        .sum();
    units / m.units_per_em * size
}

/// `s` escaped for XML text and attribute values. Characters that XML 1.0 does not allow
/// (control characters other than tab, newline and carriage return) become spaces.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_parses_and_measures() {
        assert!(metrics().is_some());
        let w = width("time [s]", 12.0);
        assert!(w > 30.0 && w < 70.0, "{w}");
        assert!(width("WWW", 10.0) > width("iii", 10.0));
        assert!(width("η = 8", 10.0) > 0.0);
        assert_eq!(width("", 10.0), 0.0);
    }

    #[test]
    fn escapes() {
        assert_eq!(escape("a<b & c>\"d'"), "a&lt;b &amp; c&gt;&quot;d&apos;");
        assert_eq!(escape("x\u{1}y\nz"), "x y z");
        assert_eq!(escape("η₁"), "η₁");
    }
}
