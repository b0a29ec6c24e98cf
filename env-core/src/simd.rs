//! The one door to the CPU's vector instructions: which instruction path runs, chosen once
//! at run time, and the AVX2 kernels of the state reading.
//!
//! The workspace is built for the baseline of its target (any x86-64, any aarch64), so a
//! wheel or a `cargo install` runs on every CPU of its architecture. A hot loop — a
//! learner's trials, the lockstep learners, the batch kernel — is written once, generic
//! over an [`Isa`] token, and [`dispatch`] runs it either as it is ([`Portable`]) or compiled
//! inside a function that enables AVX2, FMA, BMI1/2, LZCNT and POPCNT ([`Avx2`], the
//! x86-64-v3 instructions the code uses), when the CPU has them. Inside that function
//! every `mul_add` is one fused instruction and the lane operations of
//! [`F64x4`] are 256-bit ones; in the portable path `mul_add` is the C library's
//! `fma`, rounded once as well. So every path gives the same bits; only its speed differs.
//!
//! The environment variable `TWOLINK_SIMD` chooses a path for the whole process:
//! `portable` forces the portable code, `avx2` asks for AVX2 (the portable code where the
//! CPU lacks it), and `auto` or no value takes the fastest the CPU has. The tests run every
//! path the machine can run and compare the results.
//!
//! The lane types live here too: [`F64x4`] and the [`Real`] the physics is written over,
//! [`Arms4`] (four arms in lockstep, for the trainers' learners) and [`Accel`], the
//! intermediate terms of one step. Other crates of the workspace use them; they are no part
//! of the public API.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU8, Ordering};

pub use crate::dynamics::Accel;
pub use crate::lanes::{F64x4, Real};
pub use crate::lockstep::{ARM_LANES, Arms4};

/// A proof of which instructions a generic loop may use: [`Portable`] or [`Avx2`]. A
/// value exists only where its instructions do.
pub trait Isa: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// The AVX2 token, if this is the AVX2 path: a constant once the loop is compiled for
    /// one path, so the other path's branch folds away.
    fn avx2(self) -> Option<Avx2>;
}

/// Plain Rust, for any CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Portable;

impl Isa for Portable {
    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        None
    }
}

/// AVX2, FMA, BMI1/2, LZCNT and POPCNT, found on this CPU. Made only by [`Avx2::detect`]
/// and the dispatch, after detection (on a CPU of another architecture never), so holding one proves that
/// its instructions exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Avx2(());

impl Avx2 {
    /// The token, if this CPU has the instructions (whatever `TWOLINK_SIMD` says).
    pub fn detect() -> Option<Self> {
        Path::Avx2.token()
    }
}

impl Isa for Avx2 {
    #[inline(always)]
    fn avx2(self) -> Option<Avx2> {
        Some(self)
    }
}

/// An instruction path a loop can be run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Path {
    /// [`Portable`].
    Portable,
    /// [`Avx2`].
    Avx2,
}

impl Path {
    /// Every path, the portable one first.
    pub const ALL: [Path; 2] = [Path::Portable, Path::Avx2];

    /// The name `TWOLINK_SIMD` takes.
    pub const fn name(self) -> &'static str {
        match self {
            Path::Portable => "portable",
            Path::Avx2 => "avx2",
        }
    }

    /// Whether this CPU can run the path.
    pub fn is_available(self) -> bool {
        self == Path::Portable || self.token().is_some()
    }

    /// The AVX2 token if the path is [`Path::Avx2`] and the CPU has its instructions.
    fn token(self) -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        if self == Path::Avx2
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("bmi1")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("lzcnt")
            && std::arch::is_x86_feature_detected!("popcnt")
        {
            return Some(Avx2(()));
        }
        None
    }
}

/// The paths this CPU can run, the portable one first.
pub fn available() -> Vec<Path> {
    Path::ALL.into_iter().filter(|p| p.is_available()).collect()
}

/// 0 until the path is chosen, then 1 + its index in [`Path::ALL`].
static CHOSEN: AtomicU8 = AtomicU8::new(0);

/// The path [`dispatch`] takes: chosen on first use from `TWOLINK_SIMD` and the CPU (see
/// the module's text).
pub fn chosen() -> Path {
    match CHOSEN.load(Ordering::Relaxed) {
        0 => {
            let path = from_env(std::env::var("TWOLINK_SIMD").ok().as_deref());
            // Another thread may have chosen meanwhile; both chose alike.
            let _ = CHOSEN.compare_exchange(0, code(path), Ordering::Relaxed, Ordering::Relaxed);
            path
        }
        c => Path::ALL[usize::from(c - 1)],
    }
}

fn code(path: Path) -> u8 {
    1 + Path::ALL.iter().position(|&p| p == path).unwrap_or(0) as u8
}

/// The fastest available path, or the one `value` names; an unknown name or an
/// unavailable path is said once on standard error and the fastest available taken.
fn from_env(value: Option<&str>) -> Path {
    let best = *available().last().unwrap_or(&Path::Portable);
    let Some(value) = value
        .map(str::trim)
        .filter(|v| !v.is_empty() && *v != "auto")
    else {
        return best;
    };
    match Path::ALL.into_iter().find(|p| p.name() == value) {
        Some(p) if p.is_available() => p,
        Some(p) => {
            eprintln!(
                "twolink: TWOLINK_SIMD={value}: this CPU cannot run the {} path; using {}",
                p.name(),
                best.name()
            );
            best
        }
        None => {
            eprintln!(
                "twolink: TWOLINK_SIMD={value:?} is not a path; expected portable, avx2 or \
                 auto; using {}",
                best.name()
            );
            best
        }
    }
}

/// Held while a caller of [`with_path`] has the path forced.
static FORCED: Mutex<()> = Mutex::new(());

/// Runs `f` with [`chosen`] forced to `path` for the whole process (every thread), then
/// restores the path chosen before. For tests and benchmarks that run one workload on
/// every path; two callers take turns. Returns `None`, running nothing, if this CPU
/// cannot run `path`.
pub fn with_path<R>(path: Path, f: impl FnOnce() -> R) -> Option<R> {
    if !path.is_available() {
        return None;
    }
    let _turn = FORCED.lock().unwrap_or_else(|e| e.into_inner());
    let before = chosen();
    CHOSEN.store(code(path), Ordering::Relaxed);
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CHOSEN.store(code(before), Ordering::Relaxed);
    Some(out.unwrap_or_else(|p| std::panic::resume_unwind(p)))
}

/// A loop written once over [`Isa`], run by [`dispatch`] on one path.
///
/// The instructions a path enables reach only the code inlined into the loop, so `run`
/// and what it calls in its hot part are `#[inline(always)]`.
pub trait Kernel {
    /// What the loop returns.
    type Output;
    /// The loop on the instructions of `isa`.
    fn run<S: Isa>(self, isa: S) -> Self::Output;
}

/// Runs `kernel` on the [`chosen`] path.
#[inline]
pub fn dispatch<K: Kernel>(kernel: K) -> K::Output {
    run_on(chosen(), kernel)
}

/// Runs `kernel` on `path`, or on the portable path if this CPU cannot run `path`.
#[inline]
pub fn run_on<K: Kernel>(path: Path, kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(isa) = path.token() {
        // SAFETY: the token exists, so this CPU has every feature the function enables.
        #[allow(unsafe_code)]
        return unsafe { on_avx2(kernel, isa) };
    }
    let _ = path;
    kernel.run(Portable)
}

/// `kernel` compiled with the x86-64-v3 instructions the workspace uses.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
fn on_avx2<K: Kernel>(kernel: K, isa: Avx2) -> K::Output {
    kernel.run(isa)
}

/// The AVX2 kernels of [`crate::Reading`]. Each takes the [`Avx2`] token, the proof that
/// its instructions exist, and inlines into a loop that [`dispatch`] compiled for them.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
pub(crate) mod reading {
    use std::arch::x86_64::{
        _CMP_LE_OQ, _CMP_LT_OQ, _mm_add_epi64, _mm_cvtsi128_si64, _mm_unpackhi_epi64,
        _mm256_add_epi64, _mm256_and_pd, _mm256_andnot_pd, _mm256_castpd_si256,
        _mm256_castsi256_pd, _mm256_castsi256_si128, _mm256_cmp_pd, _mm256_extracti128_si256,
        _mm256_loadu_pd, _mm256_loadu_si256, _mm256_movemask_pd, _mm256_mul_epi32,
        _mm256_mul_epu32, _mm256_or_pd, _mm256_set_pd, _mm256_set1_epi64x, _mm256_set1_pd,
        _mm256_setzero_pd, _mm256_setzero_si256, _mm256_storeu_si256, _mm256_sub_epi64,
    };

    use super::Avx2;
    use crate::lanes::F64x4;
    use crate::observation::BIN_EDGES;
    use crate::reading::{HIGH, LOW, TARGET_HIGH, TARGET_LOW};

    /// The bins of `x` and whether it failed or reached the target: one compare of the
    /// four values per edge; each true lane (all ones, −1 as an integer) counts one bin.
    /// The masks of the boxes' edges give the outcome; the low side is compared once more
    /// as `x < −0.9`, so that a NaN, below no edge and above none, is not a failure.
    #[inline(always)]
    pub fn read(_: Avx2, x: [f64; 4]) -> ([u64; 4], bool, bool) {
        // SAFETY: the token proves AVX2.
        unsafe { read_avx2(x) }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn read_avx2(x: [f64; 4]) -> ([u64; 4], bool, bool) {
        let mut bins = [0u64; 4];
        // Built from the values, not loaded from memory: the state was just stored one
        // variable at a time, and a wide load of narrow stores waits for them to retire.
        let v = _mm256_set_pd(x[3], x[2], x[1], x[0]);
        let le = BIN_EDGES.map(|e| _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_set1_pd(e), v));
        let below = _mm256_cmp_pd::<_CMP_LT_OQ>(v, _mm256_set1_pd(BIN_EDGES[LOW]));
        let failed = _mm256_movemask_pd(_mm256_or_pd(below, le[HIGH])) != 0;
        let inside = _mm256_andnot_pd(le[TARGET_HIGH], le[TARGET_LOW]);
        let reached = _mm256_movemask_pd(inside) == 0b1111;
        // The nine masks summed as a tree (depth 4, not 9): the sum is −count.
        let m = le.map(|l| _mm256_castpd_si256(l));
        let add = |a, b| _mm256_add_epi64(a, b);
        let sum = add(
            add(add(m[0], m[1]), add(m[2], m[3])),
            add(add(m[4], m[5]), add(add(m[6], m[7]), m[8])),
        );
        let n = _mm256_sub_epi64(_mm256_setzero_si256(), sum);
        // SAFETY: the store writes exactly the four elements of `bins`.
        unsafe { _mm256_storeu_si256(bins.as_mut_ptr().cast(), n) };
        (bins, failed, reached)
    }

    /// [`crate::reading::read_lanes`]: per variable, one compare of the four states per
    /// edge, the masks summed as in [`read`] (−bin in each lane) and scaled by the place
    /// values, so the index needs no transposition; the boxes' masks are gathered over the
    /// variables. Returns the failed and the reached lanes as bits, and the indices.
    #[inline(always)]
    pub fn read_lanes(_: Avx2, x: &[F64x4; 4], weights: &[[u64; 4]; 4]) -> (i32, i32, [u64; 4]) {
        // SAFETY: the token proves AVX2.
        unsafe { read_lanes_avx2(x, weights) }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn read_lanes_avx2(x: &[F64x4; 4], weights: &[[u64; 4]; 4]) -> (i32, i32, [u64; 4]) {
        let mut index = [0u64; 4];
        let (mut failed, mut inside) = (
            _mm256_setzero_pd(),
            _mm256_castsi256_pd(_mm256_set1_epi64x(-1)),
        );
        let mut sum = _mm256_setzero_si256();
        for v in 0..4 {
            // SAFETY: the loads read exactly the four lanes of `x[v]` and `weights[v]`.
            let (x, w) = unsafe {
                (
                    _mm256_loadu_pd(x[v].0.as_ptr()),
                    _mm256_loadu_si256(weights[v].as_ptr().cast()),
                )
            };
            let le = BIN_EDGES.map(|e| _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_set1_pd(e), x));
            let below = _mm256_cmp_pd::<_CMP_LT_OQ>(x, _mm256_set1_pd(BIN_EDGES[LOW]));
            failed = _mm256_or_pd(failed, _mm256_or_pd(below, le[HIGH]));
            inside = _mm256_and_pd(inside, _mm256_andnot_pd(le[TARGET_HIGH], le[TARGET_LOW]));
            let m = le.map(|l| _mm256_castpd_si256(l));
            let add = |a, b| _mm256_add_epi64(a, b);
            let neg_bin = add(
                add(add(m[0], m[1]), add(m[2], m[3])),
                add(add(m[4], m[5]), add(add(m[6], m[7]), m[8])),
            );
            // −bin · weight: both fit in 32 bits, signed.
            sum = _mm256_add_epi64(sum, _mm256_mul_epi32(neg_bin, w));
        }
        let n = _mm256_sub_epi64(_mm256_setzero_si256(), sum);
        // SAFETY: the store writes exactly the four elements of `index`.
        unsafe { _mm256_storeu_si256(index.as_mut_ptr().cast(), n) };
        (
            _mm256_movemask_pd(failed),
            _mm256_movemask_pd(inside),
            index,
        )
    }

    /// `Σ a[i] · b[i]` for values below 2³² whose products and sum fit in 64 bits (bins
    /// ≤ 9, place values ≤ 1 000).
    #[inline(always)]
    pub fn dot(_: Avx2, a: [u64; 4], b: [u64; 4]) -> u64 {
        // SAFETY: the token proves AVX2.
        unsafe { dot_avx2(a, b) }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn dot_avx2(a: [u64; 4], b: [u64; 4]) -> u64 {
        // SAFETY: the loads read exactly the four elements of `a` and `b`.
        let (a, b) = unsafe {
            (
                _mm256_loadu_si256(a.as_ptr().cast()),
                _mm256_loadu_si256(b.as_ptr().cast()),
            )
        };
        let p = _mm256_mul_epu32(a, b);
        let half = _mm_add_epi64(_mm256_castsi256_si128(p), _mm256_extracti128_si256::<1>(p));
        _mm_cvtsi128_si64(_mm_add_epi64(half, _mm_unpackhi_epi64(half, half))) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::assertions_on_constants)]
    fn the_workspace_is_built_for_the_baseline_target() {
        // A build that assumed AVX2 or FMA would die with an illegal instruction on CPUs
        // without them, and would never run the portable path it ships.
        assert!(!cfg!(target_feature = "avx2"), "built for AVX2");
        assert!(!cfg!(target_feature = "fma"), "built for FMA");
    }

    #[test]
    fn the_environment_names_a_path_or_leaves_the_choice_to_the_cpu() {
        let best = *available().last().unwrap();
        assert_eq!(from_env(None), best);
        assert_eq!(from_env(Some("")), best);
        assert_eq!(from_env(Some("auto")), best);
        assert_eq!(from_env(Some("portable")), Path::Portable);
        assert_eq!(from_env(Some(" portable ")), Path::Portable);
        assert_eq!(from_env(Some("nonsense")), best);
        let avx2 = if Path::Avx2.is_available() {
            Path::Avx2
        } else {
            Path::Portable
        };
        assert_eq!(from_env(Some("avx2")), avx2);
    }

    #[test]
    fn a_forced_path_is_the_chosen_one_until_it_returns() {
        for path in available() {
            assert_eq!(with_path(path, chosen), Some(path));
        }
        #[cfg(not(target_arch = "x86_64"))]
        assert_eq!(with_path(Path::Avx2, chosen), None);
    }

    /// Which token a kernel was handed.
    struct Which;
    impl Kernel for Which {
        type Output = bool;
        #[inline(always)]
        fn run<S: Isa>(self, isa: S) -> bool {
            isa.avx2().is_some()
        }
    }

    #[test]
    fn a_kernel_runs_on_the_path_it_is_given() {
        assert!(!run_on(Path::Portable, Which));
        assert_eq!(run_on(Path::Avx2, Which), Path::Avx2.is_available());
    }
}
