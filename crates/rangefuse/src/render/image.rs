//! An 8-bit RGB raster: what the renderer draws into and the PNG writer stores.

/// A `width x height` RGB image, rows top to bottom, `#W*H` pixels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// `#W*H` pixels, row-major from the top-left corner.
    pub pixels: Vec<[u8; 3]>,
}

impl Image {
    /// An image filled with `color`.
    pub fn new(width: usize, height: usize, color: [u8; 3]) -> Self {
        Image {
            width,
            height,
            pixels: vec![color; width * height],
        }
    }

    /// The pixel at column `x`, row `y` (`None` outside).
    pub fn get(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        (x < self.width && y < self.height).then(|| self.pixels[y * self.width + x])
    }

    /// Sets the pixel at column `x`, row `y`; outside the image nothing happens.
    pub fn set(&mut self, x: i64, y: i64, color: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let w = self.width;
            self.pixels[y as usize * w + x as usize] = color;
        }
    }

    /// Fills the rectangle `[x0, x1) x [y0, y1)` (clipped to the image).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: [u8; 3]) {
        let (x0, x1) = (x0.max(0), x1.min(self.width as i64));
        let (y0, y1) = (y0.max(0), y1.min(self.height as i64));
        for y in y0..y1 {
            for x in x0..x1 {
                self.pixels[y as usize * self.width + x as usize] = color;
            }
        }
    }

    /// Draws the outline of the rectangle `[x0, x1) x [y0, y1)`, one pixel wide.
    pub fn stroke_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: [u8; 3]) {
        self.fill_rect(x0, y0, x1, y0 + 1, color);
        self.fill_rect(x0, y1 - 1, x1, y1, color);
        self.fill_rect(x0, y0, x0 + 1, y1, color);
        self.fill_rect(x1 - 1, y0, x1, y1, color);
    }

    /// Copies `src` with its top-left corner at `(x, y)` (clipped to this image).
    pub fn blit(&mut self, src: &Image, x: i64, y: i64) {
        for sy in 0..src.height {
            let ty = y + sy as i64;
            if ty < 0 || ty >= self.height as i64 {
                continue;
            }
            for sx in 0..src.width {
                let tx = x + sx as i64;
                if tx >= 0 && tx < self.width as i64 {
                    self.pixels[ty as usize * self.width + tx as usize] =
                        src.pixels[sy * src.width + sx];
                }
            }
        }
    }

    /// Fraction of the pixels that differ from `background`.
    pub fn coverage(&self, background: [u8; 3]) -> f64 {
        if self.pixels.is_empty() {
            return 0.0;
        }
        let n = self.pixels.iter().filter(|p| **p != background).count();
        n as f64 / self.pixels.len() as f64
    }
}
