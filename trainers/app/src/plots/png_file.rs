//! A figure written like every other file of a run folder: drawn into a temporary file of
//! its own beside its place, flushed and renamed into it (see [`output::write_atomic_with`]),
//! so a killed run never leaves half an image.

use std::path::Path;

use super::{Drawn, plot_err};
use crate::output::{self, OutputError};

/// Runs `draw` on a temporary PNG path in `path`'s folder, then renames the result to
/// `path`. The temporary name keeps the `.png` ending the drawing backend goes by.
pub(super) fn atomic_png(
    path: &Path,
    draw: impl FnOnce(&Path) -> Drawn,
) -> Result<(), OutputError> {
    output::write_atomic_with(path, |tmp| draw(tmp).map_err(plot_err(path)))
}
