//! Pictures side by side with text labels, like the paper's Tables 3 and 4.
//!
//! Text is drawn with the public-domain 8 x 8 bitmap font of the `font8x8`
//! crate (printable ASCII), scaled by whole pixels: nothing is loaded at run time.

use image::{Rgba, RgbaImage};

/// Height in pixels of one line of text at `scale`.
pub fn text_height(scale: u32) -> u32 {
    8 * scale.max(1)
}

/// Width in pixels of `text` at `scale` (8 pixels per character).
pub fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * 8 * scale.max(1)
}

/// Draws `text` with its top-left corner at (`x`, `y`), each font pixel a
/// `scale x scale` square; characters outside printable ASCII show as `?`;
/// whatever falls outside the image is clipped.
pub fn draw_text(img: &mut RgbaImage, x: i32, y: i32, text: &str, scale: u32, color: Rgba<u8>) {
    let s = scale.max(1) as i32;
    for (k, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() && !ch.is_ascii_control() { ch as usize } else { '?' as usize };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let x0 = x + k as i32 * 8 * s;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..s {
                    for dx in 0..s {
                        let (px, py) = (x0 + col * s + dx, y + row as i32 * s + dy);
                        if px >= 0 && py >= 0 && (px as u32) < img.width() && (py as u32) < img.height() {
                            img.put_pixel(px as u32, py as u32, color);
                        }
                    }
                }
            }
        }
    }
}

/// Colours and sizes of [`compose_side_by_side`].
#[derive(Debug, Clone, Copy)]
pub struct ComposeStyle {
    /// Font scale: 8 * scale pixels per line (default: 0 = picked from the panel height, height / 240, at least 2).
    pub scale: u32,
    /// Pixels between panels and around the picture (default: 8).
    pub gap: u32,
    /// Background of the label band and gaps (default: near-black).
    pub background: Rgba<u8>,
    /// Label colour (default: near-white).
    pub text: Rgba<u8>,
}

impl Default for ComposeStyle {
    fn default() -> Self {
        Self { scale: 0, gap: 8, background: Rgba([24, 24, 28, 255]), text: Rgba([235, 235, 235, 255]) }
    }
}

/// Places `panels` left to right, each under its label (e.g. `"reflect, frame 150"`),
/// centred in a band above it. Panels of different heights are top-aligned.
pub fn compose_side_by_side(panels: &[(String, RgbaImage)], style: &ComposeStyle) -> RgbaImage {
    let panel_h = panels.iter().map(|(_, p)| p.height()).max().unwrap_or(0);
    let scale = if style.scale > 0 { style.scale } else { (panel_h / 240).max(2) };
    let band = text_height(scale) + 2 * style.gap;
    let g = style.gap;
    let width = g + panels.iter().map(|(_, p)| p.width() + g).sum::<u32>();
    let height = band + panel_h + g;
    let mut out = RgbaImage::from_pixel(width.max(1), height.max(1), style.background);
    let mut x = g;
    for (label, p) in panels {
        image::imageops::replace(&mut out, p, x as i64, band as i64);
        let tw = text_width(label, scale) as i32;
        draw_text(&mut out, x as i32 + (p.width() as i32 - tw) / 2, g as i32, label, scale, style.text);
        x += p.width() + g;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_pixels_land_inside_the_measured_box() {
        let mut img = RgbaImage::from_pixel(100, 30, Rgba([0, 0, 0, 255]));
        draw_text(&mut img, 5, 5, "frame 150", 2, Rgba([255, 255, 255, 255]));
        let (w, h) = (text_width("frame 150", 2), text_height(2));
        let mut lit = 0;
        for (x, y, p) in img.enumerate_pixels() {
            if p[0] == 255 {
                lit += 1;
                assert!(x >= 5 && x < 5 + w && y >= 5 && y < 5 + h, "pixel {x},{y} outside the text box");
            }
        }
        assert!(lit > 100, "only {lit} text pixels");
    }
}
