//! Figures of a run, drawn natively to PNG: mean and best fitness per generation (the
//! paper's Fig. 4), the response of a trial (Fig. 6 and 8) and the success rate over trials
//! (Fig. 7). Each is written atomically, as every file of a run folder.

use std::path::Path;

use plotters::chart::MeshStyle;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::output::OutputError;
use twolink_trainers::{GenerationRecord, Sample};

mod bands;
mod genes;
mod landscape;
mod png_file;

pub use bands::{Band, Panel, bands_png};
pub use genes::genes_png;
pub use landscape::landscape_png;
use png_file::{Canvas, atomic_png};

const SIZE: (u32, u32) = (1100, 650);
const FONT: &str = "sans-serif";
const BLUE_: RGBColor = RGBColor(31, 119, 180);
const ORANGE_: RGBColor = RGBColor(255, 127, 14);
const GREEN_: RGBColor = RGBColor(44, 160, 44);
const RED_: RGBColor = RGBColor(214, 39, 40);
const GREY_: RGBColor = RGBColor(150, 150, 150);

/// What drawing a figure gives: any error of the drawing backend, or of the figure's own
/// data, to be reported with the file's path by [`plot_err`].
pub(crate) type Drawn<T = ()> = Result<T, Box<dyn std::error::Error>>;

pub(crate) fn plot_err(path: &Path) -> impl Fn(Box<dyn std::error::Error>) -> OutputError + '_ {
    move |e| OutputError::Plot {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9 + hi.abs() * 0.05);
    (lo - pad, hi + pad)
}

/// A legend's key for a line of `colour`, `width` px thick.
fn line_key(colour: RGBColor, width: u32) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(width))
}

/// Draws the legend of `chart` at `position`, in `size`-point type on a pale box.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    size: u32,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, size))
        .background_style(WHITE.mix(0.9))
        .border_style(GREY_)
        .draw()?;
    Ok(())
}

/// A y-axis tick label of every figure: the value to three decimals at most, without trailing zeros, and 0 as
/// "0" (a tick a rounding error below 0 would read "-0.0").
fn tick(y: &f64) -> String {
    let r = (y * 1000.0).round() / 1000.0;
    format!("{}", if r == 0.0 { 0.0 } else { r })
}

/// The axes of every figure's chart: their descriptions, y ticks by [`tick`], labels in
/// `size`-point type and a light grid; the caller adds what is its own and draws them.
fn axes<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_desc: &str,
    y_desc: impl Into<String>,
    size: u32,
) -> MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, DB> {
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .y_label_formatter(&tick)
        .label_style((FONT, size))
        .light_line_style(RGBColor(235, 235, 235));
    mesh
}

/// An x-axis tick label of a count (generations, trials): the whole number.
fn whole(x: &f64) -> String {
    format!("{x:.0}")
}

/// Fig. 4: mean, best and worst fitness per generation.
pub fn fitness_png(
    path: &Path,
    history: &[GenerationRecord],
    trials: u32,
) -> Result<(), OutputError> {
    atomic_png(path, SIZE, |root| {
        let biggest = history
            .iter()
            .map(|r| r.stats.best_fitness.abs().max(r.stats.min_fitness.abs()))
            .max()
            .unwrap_or(0);
        let (scale, unit) = if biggest >= 100_000 {
            (1e6, " (×10⁶)")
        } else {
            (1.0, "")
        };
        let n = history.len().max(1) as f64;
        let (y0, y1) = bounds(history.iter().flat_map(|r| {
            [
                r.stats.best_fitness as f64 / scale,
                r.stats.min_fitness as f64 / scale,
            ]
        }));
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Fitness per generation (cf. the paper's Fig. 4)",
                (FONT, 26),
            )
            .margin(18)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(0.5..n + 0.5, y0..y1)?;
        axes(
            &mut chart,
            "generation",
            format!("fitness, Σ rewards over {trials} trials{unit}"),
            16,
        )
        .x_label_formatter(&whole)
        .draw()?;
        let series = |f: &dyn Fn(&GenerationRecord) -> f64| -> Vec<(f64, f64)> {
            history
                .iter()
                .map(|r| (r.stats.generation as f64, f(r) / scale))
                .collect()
        };
        let band: Vec<(f64, f64)> = series(&|r| r.stats.best_fitness as f64)
            .into_iter()
            .chain(series(&|r| r.stats.min_fitness as f64).into_iter().rev())
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(band, BLUE_.mix(0.12))))?
            .label("range (worst to best)")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 6), (x + 24, y + 6)], BLUE_.mix(0.2).filled())
            });
        chart
            .draw_series(LineSeries::new(
                series(&|r| r.stats.best_fitness as f64),
                ORANGE_.stroke_width(2),
            ))?
            .label("best")
            .legend(line_key(ORANGE_, 2));
        chart
            .draw_series(LineSeries::new(
                series(&|r| r.stats.mean_fitness),
                BLUE_.stroke_width(3),
            ))?
            .label("mean")
            .legend(line_key(BLUE_, 3));
        legend(&mut chart, SeriesLabelPosition::LowerRight, 18)?;
        Ok(())
    })
}

/// Fig. 6 / Fig. 8: angles, rates and (if any) torques of one trial against time, with the
/// target band of Table 3 shaded.
pub fn response_png(
    path: &Path,
    title: &str,
    start: [f64; 4],
    samples: &[Sample],
) -> Result<(), OutputError> {
    let acts = samples.iter().any(|s| s.tau != [0.0, 0.0]);
    let size = (SIZE.0, if acts { 900 } else { 700 });
    atomic_png(path, size, |root| {
        let root = root.titled(title, (FONT, 26))?;
        let panels = root.split_evenly((if acts { 3 } else { 2 }, 1));
        let mut rows: Vec<(f64, [f64; 4], [f64; 2])> = vec![(0.0, start, [0.0, 0.0])];
        rows.extend(samples.iter().map(|s| (s.t, s.state.to_array(), s.tau)));
        let t_end = rows.last().map_or(1.0, |r| r.0).max(1e-3);
        let specs: [(&str, [usize; 2], [&str; 2]); 2] = [
            ("joint angle (rad)", [0, 1], ["q1", "q2"]),
            ("joint rate (rad/s)", [2, 3], ["dq1/dt", "dq2/dt"]),
        ];
        for (panel, (ylabel, idx, names)) in panels.iter().zip(specs) {
            let (y0, y1) = bounds(
                rows.iter()
                    .flat_map(|r| [r.1[idx[0]], r.1[idx[1]], -0.12, 0.12]),
            );
            let mut chart = ChartBuilder::on(panel)
                .margin(14)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..t_end, y0..y1)?;
            axes(&mut chart, "time (s)", ylabel, 15).draw()?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, -0.1), (t_end, 0.1)],
                    GREEN_.mix(0.15).filled(),
                )))?
                .label("target band [−0.1, 0.1)")
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 24, y + 6)], GREEN_.mix(0.3).filled())
                });
            for (k, (&i, color)) in idx.iter().zip([BLUE_, ORANGE_]).enumerate() {
                chart
                    .draw_series(LineSeries::new(
                        rows.iter().map(|r| (r.0, r.1[i])),
                        color.stroke_width(2),
                    ))?
                    .label(names[k])
                    .legend(line_key(color, 2));
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight, 16)?;
        }
        if acts {
            let mut chart = ChartBuilder::on(&panels[2])
                .margin(14)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..t_end, -0.55..0.55)?;
            axes(&mut chart, "time (s)", "torque (N·m)", 15).draw()?;
            for (j, color, name) in [(0, BLUE_, "τ1"), (1, RED_, "τ2")] {
                chart
                    .draw_series(LineSeries::new(
                        rows.iter().skip(1).map(|r| (r.0, r.2[j])),
                        color.stroke_width(1),
                    ))?
                    .label(name)
                    .legend(line_key(color, 2));
            }
            legend(&mut chart, SeriesLabelPosition::MiddleRight, 16)?;
        }
        Ok(())
    })
}

/// Fig. 7: success rate per window of trials.
pub fn success_rate_png(
    path: &Path,
    rates: &[(usize, f64)],
    window: usize,
) -> Result<(), OutputError> {
    atomic_png(path, SIZE, |root| {
        let n = rates.last().map_or(1, |r| r.0) as f64;
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Success rate of Q-learning on the bare arm (cf. the paper's Fig. 7)",
                (FONT, 26),
            )
            .margin(18)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..n, 0.0..1.02)?;
        axes(
            &mut chart,
            "trials",
            format!("success rate per {window} trials"),
            16,
        )
        .x_label_formatter(&whole)
        .draw()?;
        let pts: Vec<(f64, f64)> = rates.iter().map(|&(t, r)| (t as f64, r)).collect();
        chart.draw_series(LineSeries::new(pts.clone(), BLUE_.stroke_width(3)))?;
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, BLUE_.filled())))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn tick_labels_are_short_and_never_negative_zero() {
        for (y, label) in [
            (-1e-17, "0"),
            (-0.0, "0"),
            (0.0, "0"),
            (0.1 + 0.2, "0.3"),
            (0.15, "0.15"),
            (-0.3, "-0.3"),
            (2.0, "2"),
        ] {
            assert_eq!(tick(&y), label, "{y}");
        }
    }
}
