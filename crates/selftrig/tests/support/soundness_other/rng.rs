//! The fuzzer of the other engines's random choices: the shared [`Rng`] with this fuzzer's salt.

#[path = "../rng.rs"]
mod shared;

pub use shared::Rng;

impl Rng {
    /// The generator of `seed`.
    pub fn new(seed: u64) -> Self {
        Rng::salted(seed, 0x0e7e_5eed)
    }
}
