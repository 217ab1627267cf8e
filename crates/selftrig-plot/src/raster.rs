//! SVG to pixels with resvg, using the embedded font.

use std::sync::{Arc, OnceLock};

use resvg::tiny_skia::{Color, Pixmap, Transform};
use resvg::usvg::{self, fontdb};

use crate::text::{FONT, FONT_FAMILY};
use crate::{Figure, PlotError};

/// Largest side of a PNG, in pixels.
const MAX_SIDE: u64 = 20_000;
/// Largest number of pixels of a PNG.
const MAX_PIXELS: u64 = 100_000_000;

/// A font database holding only the embedded font, which is also the default for every
/// generic family.
fn font_db() -> Arc<fontdb::Database> {
    static DB: OnceLock<Arc<fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = fontdb::Database::new();
        db.load_font_source(fontdb::Source::Binary(Arc::new(FONT)));
        db.set_sans_serif_family(FONT_FAMILY);
        db.set_serif_family(FONT_FAMILY);
        db.set_monospace_family(FONT_FAMILY);
        db.set_cursive_family(FONT_FAMILY);
        db.set_fantasy_family(FONT_FAMILY);
        Arc::new(db)
    })
    .clone()
}

/// The pixel size of `fig` at `scale`, checked.
pub(crate) fn pixel_size(fig: &Figure, scale: f32) -> Result<(u32, u32), PlotError> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(PlotError::InvalidScale(scale));
    }
    let (w, h) = fig.size();
    let px = |v: u32| (f64::from(v) * f64::from(scale)).round().max(1.0);
    let (pw, ph) = (px(w), px(h));
    if pw > MAX_SIDE as f64 || ph > MAX_SIDE as f64 || pw * ph > MAX_PIXELS as f64 {
        return Err(PlotError::ImageTooLarge { width: pw as u64, height: ph as u64 });
    }
    Ok((pw as u32, ph as u32))
}

/// Renders the SVG of `fig` at `scale` on a white background.
pub(crate) fn render(fig: &Figure, scale: f32) -> Result<Pixmap, PlotError> {
    let (pw, ph) = pixel_size(fig, scale)?;
    let doc = crate::svg(fig);
    let opt = usvg::Options { font_family: FONT_FAMILY.to_owned(), fontdb: font_db(), ..usvg::Options::default() };
    let tree = usvg::Tree::from_str(&doc, &opt).map_err(|e| PlotError::Render(e.to_string()))?;
    let mut pixmap = Pixmap::new(pw, ph).ok_or_else(|| PlotError::Render(format!("cannot allocate {pw}x{ph} pixels")))?;
    pixmap.fill(Color::WHITE);
    let (w, h) = fig.size();
    // Scale so the document exactly fills the rounded pixel size.
    let sx = pw as f32 / w as f32;
    let sy = ph as f32 / h as f32;
    resvg::render(&tree, Transform::from_scale(sx, sy), &mut pixmap.as_mut());
    Ok(pixmap)
}
