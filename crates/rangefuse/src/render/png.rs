//! PNG files: the one place that touches the `png` crate.

use std::path::Path;

use super::error::RenderError;
use super::image::Image;
use crate::io::atomic::AtomicFile;

/// The image as PNG bytes (8-bit RGB, default compression, no metadata, so equal images
/// give equal bytes).
pub fn encode_png(img: &Image) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, img.width as u32, img.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc
            .write_header()
            .map_err(|e| RenderError::Encode(e.to_string()))?;
        let data: Vec<u8> = img.pixels.iter().flatten().copied().collect();
        w.write_image_data(&data)
            .map_err(|e| RenderError::Encode(e.to_string()))?;
        w.finish().map_err(|e| RenderError::Encode(e.to_string()))?;
    }
    Ok(out)
}

/// Reads PNG bytes of 8-bit grey, grey and alpha, RGB or RGBA (alpha dropped; palettes
/// expanded) into an RGB image.
pub fn decode_png(bytes: &[u8]) -> Result<Image, RenderError> {
    let err = |e: png::DecodingError| RenderError::Decode(e.to_string());
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().map_err(err)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| RenderError::Decode("image too large".into()))?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(err)?;
    let (w, h) = (info.width as usize, info.height as usize);
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err(RenderError::Decode("palette not expanded".into())),
    };
    let stride = info.line_size;
    let mut pixels = Vec::with_capacity(w * h);
    for y in 0..h {
        let row = &buf[y * stride..y * stride + w * channels];
        for px in row.chunks_exact(channels) {
            pixels.push(if channels < 3 {
                [px[0]; 3]
            } else {
                [px[0], px[1], px[2]]
            });
        }
    }
    Ok(Image {
        width: w,
        height: h,
        pixels,
    })
}

/// Writes the image as a PNG file (complete or not at all).
pub fn write_png(path: &Path, img: &Image) -> Result<(), RenderError> {
    let bytes = encode_png(img)?;
    let mut f = AtomicFile::create(path)?;
    f.write_all(&bytes)?;
    f.commit()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let mut img = Image::new(7, 5, [10, 20, 30]);
        img.set(3, 2, [255, 0, 128]);
        let bytes = encode_png(&img).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert_eq!(decode_png(&bytes).unwrap(), img);
        assert!(decode_png(b"not a png").is_err());
    }
}
