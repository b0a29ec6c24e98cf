//! `genes.png`: how the population's genes change over the generations. Above, the share
//! of the population that observes the angles, observes the rates and may act (learns);
//! below, for each gain, the share of the population at each of its ten values (a column
//! per generation, darker = more) with the mean drawn over it.

use std::path::Path;

use plotters::prelude::*;

use super::{BLUE_, Canvas, Drawn, FONT, GREEN_, ORANGE_, RED_, atomic_png, axes, tick, whole};
use crate::output::OutputError;
use twolink_trainers::genes::{GAIN_NAMES, GeneRow};

const SIZE: (u32, u32) = (1100, 1150);
/// A curve of the top panel: its name, colour and value per generation.
type Curve = (&'static str, RGBColor, fn(&GeneRow) -> f64);

const DEEP: RGBColor = RGBColor(8, 48, 107);

/// Draws `genes.png` of `rows` (one per generation).
pub fn genes_png(path: &Path, rows: &[GeneRow], title: &str) -> Result<(), OutputError> {
    atomic_png(path, SIZE, |root| draw(root, rows, title))
}

/// The share at which a cell is darkest: a gain converges when half the population holds
/// one value.
const FULL: f64 = 0.5;

fn shade(share: f64) -> RGBColor {
    // White at 0, deep blue from FULL on.
    let x = (share / FULL).clamp(0.0, 1.0);
    let mix = |a: u8| (255.0 + (f64::from(a) - 255.0) * x).round() as u8;
    RGBColor(mix(DEEP.0), mix(DEEP.1), mix(DEEP.2))
}

fn draw(root: &Canvas, rows: &[GeneRow], title: &str) -> Drawn {
    let root = root.titled(title, (FONT, 24))?;
    let (top, bottom) = root.split_vertically(400);
    let (top, key) = top.split_horizontally(800);
    let n = rows.len().max(1) as f64;
    let xs = 0.5..n + 0.5;

    let mut chart = ChartBuilder::on(&top)
        .caption(
            "genes 1–3: share of the population with allele 1",
            (FONT, 19),
        )
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xs.clone(), 0.0..1.02)?;
    axes(&mut chart, "generation", "share of the population", 15)
        .x_label_formatter(&whole)
        .draw()?;
    let lines: [Curve; 3] = [
        ("gene 1: observes q1, q2", BLUE_, |r| r.observes_angles),
        ("gene 2: observes dq1/dt, dq2/dt", GREEN_, |r| {
            r.observes_rates
        }),
        ("gene 3: may act (learns)", RED_, |r| r.acts),
    ];
    for (name, colour, value) in lines {
        chart.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.generation as f64, value(r))),
            colour.stroke_width(if name.starts_with("gene 3") { 3 } else { 2 }),
        ))?;
    }
    // The key beside the chart, where no curve can hide under it.
    let text = |size| TextStyle::from((FONT, size).into_font());
    // A curve's entry: its line, its name after it.
    let entry = |name: &str, colour: RGBColor, y: i32| -> Drawn {
        key.draw(&PathElement::new(
            vec![(10, y), (40, y)],
            colour.stroke_width(3),
        ))?;
        Ok(key.draw_text(name, &text(16), (48, y - 9))?)
    };
    for (i, (name, colour, _)) in lines.iter().enumerate() {
        entry(name, *colour, 90 + 34 * i as i32)?;
    }
    let y = 90 + 34 * 3 + 20;
    key.draw_text("below, per gain:", &text(16), (10, y))?;
    for (i, share) in [0.0, 0.1, 0.2, 0.3, 0.4, 0.5].iter().enumerate() {
        let x = 10 + 40 * i as i32;
        // The swatch, then its frame.
        for style in [
            shade(*share).filled(),
            RGBColor(190, 190, 190).stroke_width(1),
        ] {
            key.draw(&Rectangle::new([(x, y + 26), (x + 40, y + 46)], style))?;
        }
        key.draw_text(&tick(share), &text(13), (x + 14, y + 50))?;
    }
    for (i, line) in [
        "share of the population at",
        "each value (0.5 and more: darkest)",
    ]
    .iter()
    .enumerate()
    {
        key.draw_text(line, &text(14), (10, y + 70 + 18 * i as i32))?;
    }
    entry("mean", ORANGE_, y + 124)?;

    let panels = bottom.split_evenly((2, 2));
    let units = ["N·m·s/rad", "N·m·s/rad", "N·m/rad", "N·m/rad"];
    for (k, panel) in panels.iter().enumerate() {
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("gene {}: {} ({})", 4 + k, GAIN_NAMES[k], units[k]),
                (FONT, 17),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(xs.clone(), -0.05..0.95)?;
        axes(
            &mut chart,
            "generation",
            format!("{} ({})", GAIN_NAMES[k], units[k]),
            14,
        )
        .x_label_formatter(&whole)
        .disable_mesh()
        .draw()?;
        chart.draw_series(rows.iter().flat_map(|r| {
            let g = r.generation as f64;
            r.gain_shares[k].iter().enumerate().map(move |(v, &share)| {
                let y = v as f64 / 10.0;
                Rectangle::new(
                    [(g - 0.5, y - 0.05), (g + 0.5, y + 0.05)],
                    shade(share).filled(),
                )
            })
        }))?;
        chart.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.generation as f64, r.gains[k].mean)),
            ORANGE_.stroke_width(3),
        ))?;
    }
    Ok(())
}
