//! Errors the engine reports for bad input. Every public entry point returns
//! `Result<_, CoreError>` instead of panicking on user data.

use std::fmt;

/// What was wrong with the input, in words a user can act on.
#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// An RGBA buffer whose length is not `width * height * 4`.
    BufferSize {
        /// Which buffer.
        what: &'static str,
        /// Its length in bytes for its size.
        expected: usize,
        /// Its length as given.
        actual: usize,
    },
    /// An image with a zero or unreasonable dimension.
    ImageSize {
        /// Which image.
        what: &'static str,
        /// Its width in pixels.
        width: usize,
        /// Its height in pixels.
        height: usize,
    },
    /// A point list of the wrong length or with non-finite coordinates.
    Points(String),
    /// A frame whose size differs from the first frame of the video model.
    FrameSizeChanged {
        /// The first frame's width and height.
        expected: (usize, usize),
        /// This frame's.
        actual: (usize, usize),
    },
    /// A parameter outside its valid range.
    Parameter(String),
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::BufferSize { what, expected, actual } => {
                write!(f, "{what}: RGBA buffer has {actual} bytes, expected {expected} (width × height × 4)")
            }
            CoreError::ImageSize { what, width, height } => {
                write!(f, "{what}: image size {width}×{height} is not usable")
            }
            CoreError::Points(msg) => write!(f, "points: {msg}"),
            CoreError::FrameSizeChanged { expected, actual } => write!(
                f,
                "video frame is {}×{}, but the video model started at {}×{}",
                actual.0, actual.1, expected.0, expected.1
            ),
            CoreError::Parameter(msg) => write!(f, "parameter: {msg}"),
        }
    }
}

impl std::error::Error for CoreError {}
