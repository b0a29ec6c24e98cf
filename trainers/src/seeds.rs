//! Derivation of independent seeds from a run's seed, so that every random stream depends on
//! what it is for and never on thread scheduling.

pub use twolink_env_core::splitmix64;

/// A seed for stream `stream` of a run seeded with `seed`.
#[inline]
pub const fn mix(seed: u64, stream: u64) -> u64 {
    splitmix64(seed ^ splitmix64(stream))
}
