//! `response.gif`: a recorded trial as an animation, drawn frame by frame by the env's
//! renderer (links, target pose, springs and dampers) in real time at 25 frames per second,
//! with the time, the torques and the outcome written below the arm.
//!
//! The renderer paints a handful of flat colours, so the GIF needs no lossy quantisation:
//! the palette is every colour the frames use (the text's anti-aliasing is put on a ramp of
//! 16 greys), and each frame after the first stores only the rectangle that changed, its
//! unchanged pixels transparent — a few hundred kB for a 10 s trial.

use std::path::Path;

use plotters::prelude::*;
use twolink_env_core::{ArmParams, ArmState, Outcome, TaskParams, render};

use crate::output::{self, OutputError};
use crate::plots::{Drawn, plot_err};
use twolink_trainers::Sample;

/// Frames per second of arm time; the GIF plays in real time.
pub const FPS: u32 = 25;
const TEXT_PX: usize = 80;
const TEXT: [u8; 3] = [35, 35, 35];
const GREYS: u32 = 16;
/// Hold of the first frame and of the last one (centiseconds).
const HOLD_START: u16 = 60;
const HOLD_END: u16 = 200;

/// Writes `response.gif`-style animation of a trial to `path` (atomically): the arm of
/// `params` from `task.start` through `samples` (one per step of `task.dt`), with `caption`
/// under it.
pub fn response_gif(
    path: &Path,
    params: &ArmParams,
    task: &TaskParams,
    samples: &[Sample],
    caption: &str,
) -> Result<(), OutputError> {
    let shots = shots(task.start.to_array(), samples, task.dt);
    let bytes = encode(params, &shots, caption).map_err(plot_err(path))?;
    output::write_atomic(path, &bytes)
}

/// One frame's state and what is written under it.
struct Shot {
    state: ArmState,
    text: String,
    end: String,
}

fn shots(start: [f64; 4], samples: &[Sample], dt: f64) -> Vec<Shot> {
    let every = ((1.0 / f64::from(FPS)) / dt).round().max(1.0) as usize;
    let torque = |tau: [f64; 2]| format!("τ = ({:+.1}, {:+.1}) N·m", tau[0], tau[1]);
    let mut out = vec![Shot {
        state: ArmState::from_array(start),
        text: format!("t = 0.00 s    {}", torque([0.0, 0.0])),
        end: String::new(),
    }];
    for (i, s) in samples.iter().enumerate() {
        let last = i + 1 == samples.len();
        if (i + 1) % every != 0 && !last {
            continue;
        }
        let end = match (last, Outcome::of(&s.state)) {
            (false, _) => String::new(),
            (true, Outcome::Success) => format!("reached the target at {:.3} s", s.t),
            (true, Outcome::Failure) => format!("failed at {:.3} s", s.t),
            (true, Outcome::Running) => format!("timed out at {:.3} s", s.t),
        };
        out.push(Shot {
            state: s.state,
            text: format!("t = {:.2} s    {}", s.t, torque(s.tau)),
            end,
        });
    }
    out
}

/// Side of the square the renderer draws (pixels); each frame shows the part of it the
/// trial uses.
const RENDER_PX: usize = 600;
/// Least width of a frame (pixels), for the text.
const MIN_WIDTH: usize = 470;
const PAD: usize = 24;

/// A rectangle of the rendered square: `x0..x1` × `y0..y1` (pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Crop {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl Crop {
    const fn width(&self) -> usize {
        self.x1 - self.x0
    }
    const fn height(&self) -> usize {
        self.y1 - self.y0
    }
}

/// What [`survey`] finds: the crop, the renderer's colours and its background.
type Survey = (Crop, Vec<[u8; 3]>, [u8; 3]);

/// The part of the rendered square every frame of the trial draws on (base, target pose and
/// the arm wherever it goes), padded and at least `MIN_WIDTH` wide; and every colour the
/// renderer used, in order of first use.
fn survey(params: &ArmParams, shots: &[Shot]) -> Drawn<Survey> {
    let n = RENDER_PX;
    let (mut x0, mut y0, mut x1, mut y1) = (n, n, 0, 0);
    let mut colours: Vec<[u8; 3]> = Vec::new();
    // The renderer paints runs of one colour: a pixel like the last one is no news.
    let mut last_new: Option<[u8; 3]> = None;
    let mut bg = [0; 3];
    for shot in shots {
        let f = render(params, &shot.state, n, n)?;
        bg = f.pixel(0, 0);
        for (i, px) in f.rgb.chunks_exact(3).enumerate() {
            let c = [px[0], px[1], px[2]];
            if c == bg {
                continue;
            }
            let (x, y) = (i % n, i / n);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
            if last_new != Some(c) && !colours.contains(&c) {
                colours.push(c);
            }
            last_new = Some(c);
        }
    }
    if !colours.contains(&bg) {
        colours.insert(0, bg);
    }
    let mut crop = Crop {
        x0: x0.saturating_sub(PAD),
        y0: y0.saturating_sub(PAD),
        x1: (x1 + PAD).min(n),
        y1: (y1 + PAD).min(n),
    };
    if crop.width() < MIN_WIDTH {
        let grow = MIN_WIDTH - crop.width();
        crop.x0 = crop.x0.saturating_sub(grow / 2);
        crop.x1 = (crop.x0 + MIN_WIDTH).min(n);
        crop.x0 = crop.x1 - MIN_WIDTH;
    }
    Ok((crop, colours, bg))
}

/// The ink of the text at coverage `a` (0…1) over the background, on the ramp of greys.
fn ink(bg: [u8; 3], a: f64) -> [u8; 3] {
    let a = (a.clamp(0.0, 1.0) * f64::from(GREYS - 1)).round() / f64::from(GREYS - 1);
    std::array::from_fn(|k| {
        (f64::from(bg[k]) + (f64::from(TEXT[k]) - f64::from(bg[k])) * a).round() as u8
    })
}

/// The RGB pixels of one frame: the cropped arm above, the text strip below.
fn frame_rgb(
    params: &ArmParams,
    shot: &Shot,
    caption: &str,
    crop: Crop,
    bg: [u8; 3],
) -> Drawn<Vec<u8>> {
    let arm = render(params, &shot.state, RENDER_PX, RENDER_PX)?;
    let w = crop.width();
    let mut rgb = Vec::with_capacity(3 * w * (crop.height() + TEXT_PX));
    for y in crop.y0..crop.y1 {
        let row = 3 * (y * RENDER_PX);
        rgb.extend_from_slice(&arm.rgb[row + 3 * crop.x0..row + 3 * crop.x1]);
    }
    let mut strip = vec![0u8; w * TEXT_PX * 3];
    {
        let root =
            BitMapBackend::with_buffer(&mut strip, (w as u32, TEXT_PX as u32)).into_drawing_area();
        root.fill(&RGBColor(bg[0], bg[1], bg[2]))?;
        let colour = RGBColor(TEXT[0], TEXT[1], TEXT[2]);
        let style = |size| TextStyle::from(("sans-serif", size).into_font()).color(&colour);
        for (k, (line, size)) in [
            (shot.text.as_str(), 16),
            (shot.end.as_str(), 16),
            (caption, 13),
        ]
        .into_iter()
        .enumerate()
        {
            root.draw_text(line, &style(size), (10, 4 + 24 * k as i32))?;
        }
        root.present()?;
    }
    // Anti-aliased text onto the ramp of greys between the background and the ink.
    let luma =
        |p: &[u8]| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]);
    let (l_bg, l_ink) = (luma(&bg), luma(&TEXT));
    // Most of the strip is background: a pixel like the last one gets the last one's ink.
    let mut last: Option<([u8; 3], [u8; 3])> = None;
    for px in strip.chunks_exact_mut(3) {
        let c = [px[0], px[1], px[2]];
        let out = match last {
            Some((was, out)) if was == c => out,
            _ => ink(bg, (l_bg - luma(px)) / (l_bg - l_ink)),
        };
        last = Some((c, out));
        px.copy_from_slice(&out);
    }
    rgb.extend_from_slice(&strip);
    Ok(rgb)
}

fn encode(params: &ArmParams, shots: &[Shot], caption: &str) -> Drawn<Vec<u8>> {
    let (crop, mut colours, bg) = survey(params, shots)?;
    for g in 0..GREYS {
        let c = ink(bg, f64::from(g) / f64::from(GREYS - 1));
        if !colours.contains(&c) {
            colours.push(c);
        }
    }
    if colours.len() > 255 {
        return Err(format!("{} colours in the frames, at most 255 fit", colours.len()).into());
    }
    // Palette indices of RGB pixels. The frames are long runs of one colour, so the colour
    // found last is tried first, then the palette in order (at most 255 entries).
    let mut last = None;
    let mut index = |c: [u8; 3]| match last {
        Some((was, i)) if was == c => Some(i),
        _ => {
            let i = colours.iter().position(|&x| x == c)? as u8;
            last = Some((c, i));
            Some(i)
        }
    };
    // The last palette entry marks the pixels a frame leaves as they were.
    let clear = colours.len() as u8;
    let mut palette: Vec<u8> = colours.concat();
    palette.extend_from_slice(&[0, 0, 0]);

    let (w, h) = (crop.width(), crop.height() + TEXT_PX);
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w as u16, h as u16, &palette)?;
        enc.set_repeat(gif::Repeat::Infinite)?;
        let mut previous: Option<Vec<u8>> = None;
        let delay = (100 / FPS) as u16;
        for (k, shot) in shots.iter().enumerate() {
            let idx = frame_rgb(params, shot, caption, crop, bg)?
                .chunks_exact(3)
                .map(|px| index([px[0], px[1], px[2]]))
                .collect::<Option<Vec<u8>>>()
                .ok_or("a frame has a colour outside the palette")?;
            let (x0, y0, x1, y1, pixels) = match &previous {
                None => (0, 0, w, h, idx.clone()),
                Some(prev) => changed(prev, &idx, w, h, clear),
            };
            let frame = gif::Frame {
                left: x0 as u16,
                top: y0 as u16,
                width: (x1 - x0) as u16,
                height: (y1 - y0) as u16,
                buffer: pixels.into(),
                transparent: previous.as_ref().map(|_| clear),
                dispose: gif::DisposalMethod::Keep,
                delay: match k {
                    0 => HOLD_START,
                    _ if k + 1 == shots.len() => HOLD_END,
                    _ => delay,
                },
                ..gif::Frame::default()
            };
            enc.write_frame(&frame)?;
            previous = Some(idx);
        }
    }
    Ok(out)
}

/// The rectangle `[x0, x1) × [y0, y1)` where `now` differs from `prev` (at least one pixel,
/// so a still frame is still a frame) and its pixels, `clear` where nothing changed.
fn changed(
    prev: &[u8],
    now: &[u8],
    w: usize,
    h: usize,
    clear: u8,
) -> (usize, usize, usize, usize, Vec<u8>) {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if prev[y * w + x] != now[y * w + x] {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x + 1);
                y1 = y1.max(y + 1);
            }
        }
    }
    if x1 == 0 {
        return (0, 0, 1, 1, vec![clear]);
    }
    let mut pixels = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y * w + x;
            pixels.push(if prev[i] == now[i] { clear } else { now[i] });
        }
    }
    (x0, y0, x1, y1, pixels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_frame_per_25th_of_a_second_and_the_last_state_always() {
        let samples: Vec<Sample> = (1..=101)
            .map(|i| Sample {
                t: f64::from(i) * 0.001,
                state: ArmState::from_array([0.5, 0.5, 0.0, 0.0]),
                tau: [0.0, 0.0],
            })
            .collect();
        let s = shots([0.5, 0.5, 0.0, 0.0], &samples, 0.001);
        // The start, steps 40 and 80, and the last step (101).
        assert_eq!(s.len(), 4);
        assert!(s[1].text.starts_with("t = 0.04 s"), "{}", s[1].text);
        assert_eq!(s[3].end, "timed out at 0.101 s");
        assert!(s[2].end.is_empty());
    }
}
