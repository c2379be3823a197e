//! PNG files from an RGB buffer.

use std::path::Path;

/// Encodes `rgb` (8-bit RGB rows, `size.0 x size.1`) as PNG.
pub fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(bytes)
}

/// Writes `rgb` as a PNG file at `path`, through a temporary file and a rename.
pub fn write_png(path: &Path, rgb: &[u8], size: (u32, u32)) -> std::io::Result<()> {
    let bytes = encode_png(rgb, size).map_err(std::io::Error::other)?;
    Ok(support::write_atomically(path, &bytes)?)
}
