//! A figure written like every other file of a run folder: drawn into pixels in memory,
//! encoded as PNG there, then written by [`output::write_atomic`] (a temporary file flushed
//! and renamed into place), so every write's error is seen and a killed run never leaves
//! half an image. (The drawing backend's own file output drops the error of its last
//! write: a full disk left a truncated PNG behind a run that succeeded.)

use std::path::Path;

use image::{ColorType, ImageEncoder, codecs::png::PngEncoder};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, plot_err};
use crate::output::{self, OutputError};

/// The white canvas of `size` (width, height) pixels a figure is drawn on.
pub(crate) type Canvas<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Has `draw` draw a `size` (width, height) image on a white [`Canvas`], and writes it to
/// `path` as a PNG.
pub(crate) fn atomic_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Canvas) -> Drawn,
) -> Result<(), OutputError> {
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    let drawn = (|| {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        Ok(root.present()?)
    })();
    drawn.map_err(plot_err(path))?;
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(&pixels, size.0, size.1, ColorType::Rgb8)
        .map_err(|e| plot_err(path)(Box::new(e)))?;
    output::write_atomic(path, &png)
}
