//! Picture sizes as the command line gives them (`WIDTHxHEIGHT`).

/// The largest width or height in pixels: wgpu's guaranteed texture limit.
pub const MAX_IMAGE_SIDE: u32 = 8192;

/// Parses `WIDTHxHEIGHT` in pixels, each side in `1..=MAX_IMAGE_SIDE`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("size `{s}`: give WIDTHxHEIGHT in pixels, each 1 to {MAX_IMAGE_SIDE}, e.g. 1280x720");
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(bad());
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_name_the_fix() {
        assert_eq!(parse_size("1280x720"), Ok((1280, 720)));
        assert_eq!(parse_size("8192x1"), Ok((8192, 1)));
        for bad in ["", "x", "1280", "0x720", "1280x0", "8193x10", "-1x5", "12x34x5", " 1x1", "1x+"] {
            let e = parse_size(bad).unwrap_err();
            assert!(e.contains("WIDTHxHEIGHT"), "{bad:?}: {e}");
        }
    }
}
