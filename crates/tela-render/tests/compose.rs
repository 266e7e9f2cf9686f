//! The side-by-side compositor (CPU only).

use image::{Rgba, RgbaImage};
use tela_render::{compose_side_by_side, ComposeStyle};

#[test]
fn compose_side_by_side_labels_each_panel_above_it() {
    let a = RgbaImage::from_pixel(120, 90, Rgba([200, 0, 0, 255]));
    let b = RgbaImage::from_pixel(120, 90, Rgba([0, 0, 200, 255]));
    let style = ComposeStyle { scale: 1, ..ComposeStyle::default() };
    let out = compose_side_by_side(&[("reflect, frame 150".into(), a), ("ray-sphere".into(), b)], &style);
    let (g, band) = (style.gap, 8 + 2 * style.gap);
    assert_eq!(out.dimensions(), (3 * g + 240, band + 90 + g));
    // Panels are copied intact below the label band, left to right.
    assert_eq!(*out.get_pixel(g + 60, band + 45), Rgba([200, 0, 0, 255]));
    assert_eq!(*out.get_pixel(2 * g + 120 + 60, band + 45), Rgba([0, 0, 200, 255]));
    // Each label is drawn in text colour in the band above its own panel.
    let lit = |x0: u32, x1: u32| {
        (x0..x1)
            .flat_map(|x| (0..band).map(move |y| (x, y)))
            .filter(|&(x, y)| *out.get_pixel(x, y) == style.text)
            .count()
    };
    let (left, right) = (lit(g, g + 120), lit(2 * g + 120, 2 * g + 240));
    assert!(left > 80 && right > 40, "label pixels: {left} over the first panel, {right} over the second");
    assert!(left > right, "the longer label should light more pixels");
}
