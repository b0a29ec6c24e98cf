//! Curves with bands: a value per generation for several groups of runs (e.g. the modes of
//! an ablation over seeds), each drawn as its mean over the runs with a band from the lowest
//! to the highest run.

use std::path::Path;

use plotters::prelude::*;

use super::{
    BLUE_, Canvas, Drawn, FONT, GREEN_, GREY_, ORANGE_, RED_, atomic_png, axes, bounds, legend,
    line_key, whole,
};
use crate::output::OutputError;

/// One group's curve: per generation (from 1) the mean, least and greatest value.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// The group's name, for the legend.
    pub name: String,
    /// `(generation, mean, least, greatest)`.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// A panel: its caption and its bands.
pub type Panel = (String, Vec<Band>);

/// Draws `panels` side by side, each on its own y range with one y axis description, under
/// `title`.
pub fn bands_png(
    path: &Path,
    title: &str,
    y_desc: &str,
    panels: &[Panel],
) -> Result<(), OutputError> {
    atomic_png(path, SIZE, |root| draw(root, title, y_desc, panels))
}

/// The image's size in pixels.
const SIZE: (u32, u32) = (1300, 620);

fn draw(root: &Canvas, title: &str, y_desc: &str, panels: &[Panel]) -> Drawn {
    let root = root.titled(title, (FONT, 24))?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    let colours = [BLUE_, GREEN_, RED_, ORANGE_, GREY_];
    for (area, (caption, bands)) in areas.iter().zip(panels) {
        // Each panel its own range: a best fitness near the maximum would be a flat line on
        // the range of the means.
        let (y0, y1) = bounds(
            bands
                .iter()
                .flat_map(|b| &b.points)
                .flat_map(|p| [p.2, p.3]),
        );
        let n = bands
            .iter()
            .flat_map(|b| b.points.iter().map(|p| p.0))
            .fold(1.0, f64::max);
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 19))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(0.5..n + 0.5, y0..y1)?;
        axes(&mut chart, "generation", y_desc, 15)
            .x_label_formatter(&whole)
            .draw()?;
        for (b, &colour) in bands.iter().zip(colours.iter().cycle()) {
            let outline: Vec<(f64, f64)> = b
                .points
                .iter()
                .map(|p| (p.0, p.3))
                .chain(b.points.iter().rev().map(|p| (p.0, p.2)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(outline, colour.mix(0.15))))?;
            chart
                .draw_series(LineSeries::new(
                    b.points.iter().map(|p| (p.0, p.1)),
                    colour.stroke_width(3),
                ))?
                .label(&b.name)
                .legend(line_key(colour, 3));
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight, 16)?;
    }
    Ok(())
}
