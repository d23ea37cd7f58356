//! Borrowed views of canvas `ImageData` (RGBA, row-major, 4 bytes a pixel)
//! and single-channel planes extracted from them.

use crate::error::CoreError;

/// Largest side accepted for a photo or a frame. Canvas limits are around
/// 16384; beyond 8192 a frame costs over 256 MB and is refused with a message.
pub const MAX_SIDE: usize = 8192;

/// A borrowed RGBA image, as canvas `ImageData` lays it out.
#[derive(Clone, Copy, Debug)]
pub struct RgbaView<'a> {
    /// The pixels, `width * height * 4` bytes.
    pub data: &'a [u8],
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

impl<'a> RgbaView<'a> {
    /// Checks the buffer length and the dimensions; `what` names the image in the message.
    ///
    /// # Errors
    /// [`CoreError::BufferSize`] when `data` is not `width * height * 4` bytes,
    /// [`CoreError::ImageSize`] for a zero side or one over [`MAX_SIDE`].
    pub fn new(what: &'static str, data: &'a [u8], width: usize, height: usize) -> Result<Self, CoreError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(CoreError::ImageSize { what, width, height });
        }
        let expected = width * height * 4;
        if data.len() != expected {
            return Err(CoreError::BufferSize { what, expected, actual: data.len() });
        }
        Ok(RgbaView { data, width, height })
    }

    /// The channel `c` (0 = red, 1 = green, 2 = blue) as a plane of `f32`.
    pub fn channel_into(&self, c: usize, out: &mut Plane) {
        out.resize(self.width, self.height);
        for (dst, px) in out.data.iter_mut().zip(self.data.chunks_exact(4)) {
            *dst = px[c] as f32;
        }
    }

    /// The pixel at (x, y) clamped to the image, as [r, g, b, a].
    #[inline]
    pub fn pixel_clamped(&self, x: isize, y: isize) -> [u8; 4] {
        let xi = x.clamp(0, self.width as isize - 1) as usize;
        let yi = y.clamp(0, self.height as isize - 1) as usize;
        let i = (yi * self.width + xi) * 4;
        [self.data[i], self.data[i + 1], self.data[i + 2], self.data[i + 3]]
    }
}

/// A single-channel image of `f32`, reused between frames to avoid allocation.
#[derive(Clone, Debug, Default)]
pub struct Plane {
    /// The values, `width * height`, row-major.
    pub data: Vec<f32>,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

impl Plane {
    /// A `width` × `height` plane of zeros.
    pub fn new(width: usize, height: usize) -> Self {
        Plane { data: vec![0.0; width * height], width, height }
    }

    /// Resizes in place, keeping the allocation when it is large enough.
    pub fn resize(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.data.resize(width * height, 0.0);
    }

    /// The value at column `x`, row `y`.
    ///
    /// # Panics
    /// When (x, y) lies past the plane's last pixel.
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }
}
