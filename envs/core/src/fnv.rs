/// A 64-bit FNV-1a hash fed bytes and the bits of floats (little-endian): how the workspace
/// fingerprints a task's dynamics, a training run or an episode, so that two of them hash
/// alike only if every bit they fed is the same. Tiny, and the same few lines in Python.
#[derive(Clone, Copy, Debug)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    /// Folds in bytes.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Folds in the bits of each float.
    pub fn f32s(&mut self, xs: &[f32]) {
        for x in xs {
            self.bytes(&x.to_le_bytes());
        }
    }

    /// Folds in the bits of each float.
    pub fn f64s(&mut self, xs: &[f64]) {
        for x in xs {
            self.bytes(&x.to_le_bytes());
        }
    }

    /// The hash of everything folded in so far.
    pub fn finish(self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_its_published_test_vectors() {
        // FNV-1a 64 of "" and "a" (the reference implementation's test suite).
        assert_eq!(Fnv::default().finish(), 0xcbf2_9ce4_8422_2325);
        let mut h = Fnv::default();
        h.bytes(b"a");
        assert_eq!(h.finish(), 0xaf63_dc4c_8601_ec8c);
        let mut f = Fnv::default();
        f.f32s(&[1.5]);
        let mut b = Fnv::default();
        b.bytes(&1.5f32.to_le_bytes());
        assert_eq!(f.finish(), b.finish());
    }
}
