//! A software rasterizer of the arm, seen from above: the links, the joints, the target pose
//! (both angles 0) and, when present, the joint springs (zig-zags) and dampers (dashpots)
//! drawn between each link and its rest direction. RGB bytes, no display, no dependencies.

use crate::error::{Result, finite_and};
use crate::params::ArmParams;
use crate::state::ArmState;

/// An RGB image, row-major from the top-left, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// `height · width · 3` bytes.
    pub rgb: Vec<u8>,
}

type Rgb = [u8; 3];

const BACKGROUND: Rgb = [246, 246, 242];
const TARGET: Rgb = [168, 214, 168];
const LINK: Rgb = [40, 88, 196];
const JOINT: Rgb = [30, 30, 30];
const TIP: Rgb = [210, 50, 40];
const SPRING: Rgb = [232, 140, 20];
const DAMPER: Rgb = [128, 60, 170];
const BASE: Rgb = [120, 120, 120];

impl Frame {
    /// The colour at pixel (`x`, `y`), `x` to the right and `y` down from the top-left.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = 3 * (y as usize * self.width + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A segment of half-width `hw` with round caps (pixel coordinates).
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), hw: f64, c: Rgb) {
        let (x0, x1) = (a.0.min(b.0) - hw, a.0.max(b.0) + hw);
        let (y0, y1) = (a.1.min(b.1) - hw, a.1.max(b.1) + hw);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for y in y0.floor() as i64..=y1.ceil() as i64 {
            for x in x0.floor() as i64..=x1.ceil() as i64 {
                let (px, py) = (x as f64 + 0.5 - a.0, y as f64 + 0.5 - a.1);
                let t = if len2 > 0.0 {
                    ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (ex, ey) = (px - t * dx, py - t * dy);
                if ex * ex + ey * ey <= hw * hw {
                    self.put(x, y, c);
                }
            }
        }
    }

    fn disc(&mut self, centre: (f64, f64), r: f64, c: Rgb) {
        self.segment(centre, centre, r, c);
    }

    fn polyline(&mut self, pts: &[(f64, f64)], hw: f64, c: Rgb) {
        for w in pts.windows(2) {
            self.segment(w[0], w[1], hw, c);
        }
    }
}

/// Points of an arc around `centre` of radius `r` from angle `from` to `to` (rad, pixel
/// frame), displaced radially by `wiggle(t)` for `t` in 0..=1.
fn arc(
    centre: (f64, f64),
    r: f64,
    from: f64,
    to: f64,
    n: usize,
    wiggle: impl Fn(usize) -> f64,
) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| {
            let a = from + (to - from) * i as f64 / n as f64;
            let rr = r + wiggle(i);
            // The image's y axis points down: a world angle a is drawn at −a.
            (centre.0 + rr * a.cos(), centre.1 - rr * a.sin())
        })
        .collect()
}

/// The sides an image of [`render`] may have, in pixels.
pub const IMAGE_SIDE: std::ops::RangeInclusive<usize> = 16..=4096;

/// Draws the arm of `params` in `state` on a `width × height` image (each 16..=4096
/// pixels). The base sits at the centre; the target pose (q1 = q2 = 0) is shown in green
/// along the +x axis. A side outside [`IMAGE_SIDE`] is refused.
pub fn render(params: &ArmParams, state: &ArmState, width: usize, height: usize) -> Result<Frame> {
    for (name, v) in [("width", width), ("height", height)] {
        let expected = "an image size from 16 to 4096 pixels";
        finite_and(IMAGE_SIDE.contains(&v), name, v as f64, expected)?;
    }
    state.validate()?;
    let rgb = BACKGROUND.repeat(width * height);
    let mut f = Frame { width, height, rgb };
    let u = width.min(height) as f64 / 500.0;
    let scale = 0.45 * width.min(height) as f64 / (params.l1 + params.l2);
    let origin = (width as f64 / 2.0, height as f64 / 2.0);
    let to_px = |x: f64, y: f64| (origin.0 + x * scale, origin.1 - y * scale);

    let (q1, q2) = (state.q1, state.q2);
    let elbow = (params.l1 * q1.cos(), params.l1 * q1.sin());
    let tip = (
        elbow.0 + params.l2 * (q1 + q2).cos(),
        elbow.1 + params.l2 * (q1 + q2).sin(),
    );
    let o = to_px(0.0, 0.0);
    let e = to_px(elbow.0, elbow.1);
    let t = to_px(tip.0, tip.1);

    // Target pose.
    let target_elbow = to_px(params.l1, 0.0);
    let target_tip = to_px(params.l1 + params.l2, 0.0);
    f.polyline(&[o, target_elbow, target_tip], 7.0 * u, TARGET);

    // Springs and dampers, each between the rest direction of its joint and the link it
    // drives: joint 1 from the +x axis to link 1, joint 2 from link 1 to link 2.
    let joints = [
        (o, 0.0, q1, params.k1, params.c1),
        (e, q1, q1 + q2, params.k2, params.c2),
    ];
    let r_link = params.l1.min(params.l2) * scale;
    for (centre, rest, angle, k, c) in joints {
        if k > 0.0 {
            let amp = 0.06 * r_link;
            let pts = arc(centre, 0.36 * r_link, rest, angle, 24, |i| match i {
                0 | 24 => 0.0,
                _ if i % 2 == 0 => amp,
                _ => -amp,
            });
            f.polyline(&pts, (1.0 + 1.5 * k.min(2.0)) * u, SPRING);
        }
        if c > 0.0 {
            let r = 0.62 * r_link;
            let hw = (1.0 + 1.5 * c.min(2.0)) * u;
            let mid = 0.5 * (rest + angle);
            // The rod from the rest side, the cylinder from the link side, meeting midway.
            f.polyline(&arc(centre, r, rest, mid, 12, |_| 0.0), hw, DAMPER);
            let cyl = arc(centre, r, mid, angle, 12, |_| 0.0);
            f.polyline(&cyl, hw + 3.0 * u, DAMPER);
            let p = cyl[0];
            let (dx, dy) = (p.0 - centre.0, p.1 - centre.1);
            let n = (dx * dx + dy * dy).sqrt().max(1e-9);
            let bar = 0.08 * r_link / n;
            f.segment(
                (p.0 - dx * bar, p.1 - dy * bar),
                (p.0 + dx * bar, p.1 + dy * bar),
                1.5 * u,
                DAMPER,
            );
        }
    }

    // Base, links, joints, tip.
    f.segment(
        (o.0 - 18.0 * u, o.1 + 12.0 * u),
        (o.0 + 18.0 * u, o.1 + 12.0 * u),
        3.0 * u,
        BASE,
    );
    f.polyline(&[o, e, t], 5.0 * u, LINK);
    f.disc(o, 8.0 * u, JOINT);
    f.disc(e, 7.0 * u, JOINT);
    f.disc(t, 5.0 * u, TIP);
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(f: &Frame, c: Rgb) -> usize {
        f.rgb.chunks_exact(3).filter(|p| *p == c).count()
    }

    #[test]
    fn draws_links_target_and_joints() {
        let p = ArmParams::default();
        let f = render(&p, &ArmState::PAPER_START, 200, 150).unwrap();
        assert_eq!(f.rgb.len(), 200 * 150 * 3);
        assert!(count(&f, LINK) > 100);
        assert!(count(&f, TARGET) > 100);
        assert_eq!(f.pixel(100, 75), JOINT);
        // A bare arm has no springs or dampers.
        assert_eq!(count(&f, SPRING), 0);
        assert_eq!(count(&f, DAMPER), 0);
    }

    #[test]
    fn springs_and_dampers_appear_with_their_gains() {
        let p = ArmParams::default()
            .with_springs(0.4, 0.5)
            .with_dampers(0.7, 0.0);
        let f = render(&p, &ArmState::PAPER_START, 300, 300).unwrap();
        assert!(count(&f, SPRING) > 50);
        assert!(count(&f, DAMPER) > 20);
    }

    #[test]
    fn the_arm_moves_with_the_state() {
        let p = ArmParams::default();
        let a = render(&p, &ArmState::PAPER_START, 64, 64).unwrap();
        let b = render(&p, &ArmState::from_array([-0.5, 0.3, 0.0, 0.0]), 64, 64).unwrap();
        assert_ne!(a, b);
    }

    #[test]
    fn bad_sizes_and_states_are_errors() {
        let p = ArmParams::default();
        assert!(render(&p, &ArmState::PAPER_START, 8, 64).is_err());
        assert!(render(&p, &ArmState::from_array([f64::NAN, 0.0, 0.0, 0.0]), 64, 64).is_err());
    }
}
