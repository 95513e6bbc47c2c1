//! PNG encoding in memory, so that a caller encodes every picture before writing any and then
//! writes each atomically. Every PNG afford writes (renders, frames, maps, charts) is encoded
//! here with the `image` crate's defaults.

use anyhow::{Context, Result};
use std::io::Cursor;

/// PNG bytes of an 8-bit RGB image, row-major, `width × height × 3` bytes.
pub fn encode_rgb(width: u32, height: u32, rgb: Vec<u8>) -> Result<Vec<u8>> {
    let image = image::RgbImage::from_raw(width, height, rgb)
        .context("RGB buffer does not match the image size")?;
    encode(&image)
}

/// PNG bytes of an 8-bit grey image, row-major, `width × height` bytes.
pub fn encode_grey(width: u32, height: u32, grey: Vec<u8>) -> Result<Vec<u8>> {
    let image = image::GrayImage::from_raw(width, height, grey)
        .context("grey buffer does not match the image size")?;
    encode(&image)
}

fn encode<P: image::PixelWithColorType>(
    image: &image::ImageBuffer<P, Vec<P::Subpixel>>,
) -> Result<Vec<u8>>
where
    [P::Subpixel]: image::EncodableLayout,
{
    let mut bytes = Vec::new();
    image
        .write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png)
        .context("cannot encode PNG")?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_round_trip_and_bad_sizes_are_refused() {
        let rgb: Vec<u8> = (0..2 * 3 * 3).map(|i| i as u8 * 10).collect();
        let png = encode_rgb(2, 3, rgb.clone()).unwrap();
        let back = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(back.into_raw(), rgb);
        let png = encode_grey(3, 1, vec![0, 128, 255]).unwrap();
        let back = image::load_from_memory(&png).unwrap().to_luma8();
        assert_eq!(back.into_raw(), [0, 128, 255]);
        assert!(encode_rgb(2, 2, vec![0; 5]).is_err());
    }
}
