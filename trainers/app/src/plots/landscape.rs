//! `landscape.png`: the passive landscape as a faceted heat map. One small panel per damper
//! pair (c1 down the rows, c2 across the columns), and in each panel one cell per spring pair
//! (k1 to the right, k2 up). Green cells reach the target, the darker the sooner; red cells
//! fail, the darker the sooner; grey cells are still moving when the trial times out.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Canvas, Drawn, FONT, atomic_png};
use crate::output::OutputError;
use twolink_trainers::Genome;
use twolink_trainers::landscape::{Body, Ending, GAIN_STEPS, shares};

const CELL: i32 = 8;
const PANEL: i32 = CELL * GAIN_STEPS as i32;
const PITCH: i32 = PANEL + 10;
const LEFT: i32 = 120;
const TOP: i32 = 150;
const GRID: i32 = PITCH * GAIN_STEPS as i32;
const LEGEND_X: i32 = LEFT + GRID + 40;
const SIZE: (u32, u32) = ((LEGEND_X + 300) as u32, (TOP + GRID + 50) as u32);

const TIMEOUT: RGBColor = RGBColor(200, 200, 200);
/// Ramps from the fastest (t = 0) to the slowest (t = the trial's length) ending.
const SUCCESS_RAMP: [RGBColor; 2] = [RGBColor(0, 90, 50), RGBColor(210, 238, 160)];
const FAILURE_RAMP: [RGBColor; 2] = [RGBColor(150, 0, 30), RGBColor(253, 190, 120)];

fn ramp(r: [RGBColor; 2], x: f64) -> RGBColor {
    let x = x.clamp(0.0, 1.0);
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * x).round() as u8;
    RGBColor(
        mix(r[0].0, r[1].0),
        mix(r[0].1, r[1].1),
        mix(r[0].2, r[1].2),
    )
}

fn colour(b: &Body, max_steps: u32) -> RGBColor {
    let x = f64::from(b.steps) / f64::from(max_steps.max(1));
    match b.ending {
        Ending::Success => ramp(SUCCESS_RAMP, x),
        Ending::Failure => ramp(FAILURE_RAMP, x),
        Ending::Timeout => TIMEOUT,
    }
}

/// Draws the landscape of `bodies` (trials of at most `max_steps` steps of `dt` seconds).
pub fn landscape_png(
    path: &Path,
    bodies: &[Body],
    max_steps: u32,
    dt: f64,
    subtitle: &str,
) -> Result<(), OutputError> {
    atomic_png(path, SIZE, |root| {
        draw(root, bodies, max_steps, dt, subtitle)
    })
}

fn text(size: u32, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).pos(Pos::new(h, v))
}

/// Text read from below, centred on its point: the labels of the vertical axes.
fn upright(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font().transform(FontTransform::Rotate270))
        .pos(Pos::new(HPos::Center, VPos::Center))
}

fn draw(root: &Canvas, bodies: &[Body], max_steps: u32, dt: f64, subtitle: &str) -> Drawn {
    let [s, f, t] = shares(bodies).map(|x| 100.0 * x);
    let seconds = f64::from(max_steps) * dt;
    let title = format!(
        "{} passive bodies in one trial each: {s:.1} % reach the target, {f:.1} % fail, \
         {t:.1} % time out ({seconds} s)",
        bodies.len()
    );
    let centre = |size| text(size, HPos::Center, VPos::Center);
    let left = |size| text(size, HPos::Left, VPos::Center);
    root.draw_text(&title, &centre(24), (SIZE.0 as i32 / 2, 28))?;
    root.draw_text(subtitle, &centre(17), (SIZE.0 as i32 / 2, 60))?;

    let n = i32::from(GAIN_STEPS);
    // Column and row headers: the dampers.
    root.draw_text(
        "c2, damper of joint 2 (N·m·s/rad)",
        &centre(18),
        (LEFT + GRID / 2, TOP - 45),
    )?;
    for i in 0..n {
        let label = format!("{:.1}", f64::from(i) / 10.0);
        root.draw_text(
            &label,
            &centre(16),
            (LEFT + i * PITCH + PANEL / 2, TOP - 16),
        )?;
        root.draw_text(
            &label,
            &text(16, HPos::Right, VPos::Center),
            (LEFT - 10, TOP + i * PITCH + PANEL / 2),
        )?;
    }
    root.draw_text(
        "c1, damper of joint 1 (N·m·s/rad)",
        &upright(18),
        (LEFT - 75, TOP + GRID / 2),
    )?;

    // The cells: within a panel k1 runs to the right and k2 up.
    let cell = |genome: &Genome| {
        let [c1, c2, k1, k2] = [3, 4, 5, 6].map(|i| i32::from(genome.genes()[i]));
        (
            LEFT + c2 * PITCH + k1 * CELL,
            TOP + c1 * PITCH + (n - 1 - k2) * CELL,
        )
    };
    for b in bodies {
        let (x, y) = cell(&b.genome);
        root.draw(&Rectangle::new(
            [(x, y), (x + CELL, y + CELL)],
            colour(b, max_steps).filled(),
        ))?;
    }

    // The paper's evolved body (Fig. 5), outlined.
    let (x, y) = cell(&Genome::PAPER_BEST);
    root.draw(&Rectangle::new(
        [(x - 1, y - 1), (x + CELL + 1, y + CELL + 1)],
        BLACK.stroke_width(2),
    ))?;

    // Legend: the key of a panel, then the two time ramps and the time-out swatch.
    let kx = LEGEND_X + 70;
    let ky = TOP + 10;
    let key = 2 * PANEL;
    root.draw_text("in each panel:", &left(17), (LEGEND_X, ky - 2))?;
    let ky = ky + 20;
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (kx + i * 2 * CELL, ky + j * 2 * CELL);
            root.draw(&Rectangle::new(
                [(x, y), (x + 2 * CELL, y + 2 * CELL)],
                RGBColor(215, 215, 215).stroke_width(1),
            ))?;
        }
    }
    for i in 0..n {
        let label = format!("{:.1}", f64::from(i) / 10.0);
        if i % 3 == 0 || i == n - 1 {
            root.draw_text(
                &label,
                &text(13, HPos::Center, VPos::Top),
                (kx + i * 2 * CELL + CELL, ky + key + 4),
            )?;
            root.draw_text(
                &label,
                &text(13, HPos::Right, VPos::Center),
                (kx - 4, ky + (n - 1 - i) * 2 * CELL + CELL),
            )?;
        }
    }
    root.draw_text(
        "k1, spring of joint 1 (N·m/rad) →",
        &text(14, HPos::Center, VPos::Top),
        (kx + key / 2 - 20, ky + key + 22),
    )?;
    root.draw_text("k2 (N·m/rad) →", &upright(14), (kx - 45, ky + key / 2))?;

    let mut y = ky + key + 75;
    for (name, r) in [
        ("reaches the target after (s)", SUCCESS_RAMP),
        ("fails after (s)", FAILURE_RAMP),
    ] {
        root.draw_text(name, &left(17), (LEGEND_X, y))?;
        y += 16;
        let width = 240;
        for px in 0..width {
            let c = ramp(r, f64::from(px) / f64::from(width - 1));
            root.draw(&Rectangle::new(
                [(LEGEND_X + px, y), (LEGEND_X + px + 1, y + 22)],
                c.filled(),
            ))?;
        }
        let ticks = 5;
        for k in 0..=ticks {
            let at = LEGEND_X + k * (width - 1) / ticks;
            let label = super::tick(&(seconds * f64::from(k) / f64::from(ticks)));
            root.draw_text(&label, &text(13, HPos::Center, VPos::Top), (at, y + 26))?;
        }
        y += 70;
    }
    root.draw(&Rectangle::new(
        [(LEGEND_X, y - 11), (LEGEND_X + 22, y + 11)],
        TIMEOUT.filled(),
    ))?;
    root.draw_text(
        &format!("times out ({seconds} s)"),
        &left(17),
        (LEGEND_X + 32, y),
    )?;
    y += 40;
    root.draw(&Rectangle::new(
        [(LEGEND_X + 6, y - 5), (LEGEND_X + 16, y + 5)],
        BLACK.stroke_width(2),
    ))?;
    for (k, line) in [
        "the paper's evolved body 0007845",
        "(Fig. 5: c = 0.7, 0.8; k = 0.4, 0.5)",
    ]
    .iter()
    .enumerate()
    {
        root.draw_text(line, &left(15), (LEGEND_X + 32, y + 20 * k as i32))?;
    }
    Ok(())
}
