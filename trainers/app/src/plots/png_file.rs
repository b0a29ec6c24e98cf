//! A figure written like every other file of a run folder: drawn into pixels in memory,
//! encoded as PNG there, then written by [`output::write_atomic`] (a temporary file flushed
//! and renamed into place), so every write's error is seen and a killed run never leaves
//! half an image. (The drawing backend's own file output drops the error of its last
//! write: a full disk left a truncated PNG behind a run that succeeded.)

use std::path::Path;

use image::{ColorType, ImageEncoder, codecs::png::PngEncoder};

use super::{Drawn, plot_err};
use crate::output::{self, OutputError};

/// Has `draw` draw a `size` (width, height) image into its RGB pixels (for
/// `BitMapBackend::with_buffer`), and writes it to `path` as a PNG.
pub(crate) fn atomic_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&mut [u8]) -> Drawn,
) -> Result<(), OutputError> {
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw(&mut pixels).map_err(plot_err(path))?;
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(&pixels, size.0, size.1, ColorType::Rgb8)
        .map_err(|e| plot_err(path)(Box::new(e)))?;
    output::write_atomic(path, &png)
}
