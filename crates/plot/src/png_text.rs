//! The PNG backend with text drawn where each glyph belongs.
//!
//! plotters 0.3.7 rasterises text for bitmaps through ab_glyph but places every glyph's
//! outline at the pen position, dropping the glyph's left side bearing and rounding the pen
//! down glyph by glyph: "LS-T interval" came out as "LS-Tinterval" and "0.7" as "0 .7". This
//! wrapper keeps plotters' bitmap backend for everything else and draws text itself: the same
//! font, size, layout box, anchor and rotation as plotters, each glyph positioned at the
//! fractional pen position with its bearing and the pair's kerning.

use ab_glyph::{Font, FontRef, ScaleFont, point};
use plotters::prelude::*;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontTransform,
    text_anchor::{HPos, VPos},
};

type BitmapError = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

/// plotters' bitmap backend with text of our own.
pub(crate) struct PngBackend<'a> {
    inner: BitMapBackend<'a>,
    font: FontRef<'static>,
}

impl<'a> PngBackend<'a> {
    pub(crate) fn new(inner: BitMapBackend<'a>, font: FontRef<'static>) -> Self {
        Self { inner, font }
    }
}

/// Pixel coverage of `text` in the text's own frame (origin at the top left of plotters'
/// layout box), at plotters' scale and baseline so that boxes and labels line up as before.
pub(crate) fn glyph_coverage(font: &FontRef<'_>, size: f64, text: &str) -> Vec<(i32, i32, f32)> {
    let scaled = font.as_scaled(size as f32);
    let baseline = size as f32 / 2.0;
    let mut pen = 0f32;
    let mut prev = None;
    let mut pixels = Vec::new();
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let mut glyph = scaled.scaled_glyph(c);
        glyph.position = point(pen, baseline);
        if let Some(outline) = scaled.outline_glyph(glyph) {
            let bounds = outline.px_bounds();
            let (x0, y0) = (bounds.min.x as i32, bounds.min.y as i32);
            outline.draw(|x, y, coverage| pixels.push((x0 + x as i32, y0 + y as i32, coverage)));
        }
        pen += scaled.h_advance(id);
    }
    pixels
}

impl DrawingBackend for PngBackend<'_> {
    type ErrorType = BitmapError;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        // The layout box is plotters' own, as in its default draw_text, so that anchors and
        // the label sizes plotters estimates stay consistent with what is drawn.
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans: FontTransform = style.transform();
        let (w, h) = self.get_size();
        for (x, y, coverage) in glyph_coverage(&self.font, style.size(), text) {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let mixed = BackendColor {
                    alpha: color.alpha * f64::from(coverage),
                    rgb: color.rgb,
                };
                self.inner.draw_pixel((x, y), mixed)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn font() -> FontRef<'static> {
        FontRef::try_from_slice(include_bytes!("../assets/DejaVuSans.ttf")).unwrap()
    }

    /// Columns that hold any ink.
    fn inked_columns(pixels: &[(i32, i32, f32)]) -> std::collections::BTreeSet<i32> {
        pixels.iter().filter(|p| p.2 > 0.25).map(|p| p.0).collect()
    }

    #[test]
    fn a_space_leaves_a_gap_as_wide_as_its_advance() {
        // "T i": the space between the T's right edge and the i's stem must be a visible gap
        // of about the space's advance (plotters 0.3.7 drew the i at the pen position minus
        // its bearing, and the gap closed).
        let font = font();
        let size = 20.0;
        let scaled = font.as_scaled(size as f32);
        let space = scaled.h_advance(scaled.glyph_id(' '));
        let cols = inked_columns(&glyph_coverage(&font, size, "T i"));
        let t_only = inked_columns(&glyph_coverage(&font, size, "T"));
        let t_right = *t_only.iter().max().unwrap();
        let i_left = *cols.iter().find(|&&x| x > t_right).unwrap();
        let gap = (i_left - t_right - 1) as f32;
        assert!(
            gap >= space - 1.0,
            "gap {gap} px between T and i, the space's advance {space} px"
        );
    }

    #[test]
    fn a_glyph_starts_at_its_left_bearing() {
        // "0" has a left side bearing of about 0.07 em; its ink starts there, not at 0.
        let font = font();
        let size = 40.0;
        let scaled = font.as_scaled(size as f32);
        let id = scaled.glyph_id('0');
        let bearing = scaled.h_side_bearing(id);
        let left = *inked_columns(&glyph_coverage(&font, size, "0"))
            .iter()
            .next()
            .unwrap();
        assert!(bearing > 1.5, "bearing {bearing} px");
        assert!(
            (left as f32 - bearing).abs() <= 1.0,
            "ink starts at {left} px, bearing {bearing} px"
        );
    }
}
