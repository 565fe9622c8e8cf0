/// The project's random generator for environments: small, fast, and with a stream that is
/// fixed by its algorithm (rand's `StdRng` may change between releases).
pub type EnvRng = rand_pcg::Pcg64Mcg;

/// Derives an independent 64-bit seed for sub-stream `stream` of `master`.
///
/// Two rounds of SplitMix64 over the pair, so neighbouring masters and streams give unrelated
/// seeds. Used for per-environment and per-episode seeds in [`crate::VecEnv`], which makes results
/// independent of how work is spread over threads.
pub fn derive_seed(master: u64, stream: u64) -> u64 {
    splitmix64(splitmix64(master) ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_across_streams_and_masters() {
        let mut seen = std::collections::HashSet::new();
        for master in 0..50 {
            for stream in 0..50 {
                assert!(seen.insert(derive_seed(master, stream)));
            }
        }
    }

    #[test]
    fn derived_seeds_are_stable() {
        // Pinned so that a change of the derivation (which would silently change every committed
        // result) fails loudly.
        assert_eq!(derive_seed(0, 0), 0xA706_DD2F_4D19_7E6F);
        assert_ne!(derive_seed(1, 0), derive_seed(0, 1));
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
