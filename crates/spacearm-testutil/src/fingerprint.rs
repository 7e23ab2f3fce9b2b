//! [`Fingerprint`]: FNV-1a (64 bits) over the bits of what a test or harness computed, to check
//! that two runs, builds or versions give the same numbers bit for bit.

/// FNV-1a, 64 bits, fed byte by byte (little-endian words). `.0` is the value so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fingerprint(pub u64);

impl Default for Fingerprint {
    fn default() -> Self {
        Self::new()
    }
}

impl Fingerprint {
    /// The FNV-1a offset basis.
    pub fn new() -> Self {
        Fingerprint(0xcbf2_9ce4_8422_2325)
    }

    /// Folds in `b`.
    pub fn bytes(&mut self, b: &[u8]) {
        for x in b {
            self.0 ^= *x as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// Folds in `x` (its 8 little-endian bytes).
    pub fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }

    /// Folds in the bits of `x` (so `-0.0` and `0.0`, and NaN payloads, differ).
    pub fn f(&mut self, x: f64) {
        self.u64(x.to_bits());
    }

    /// Folds in the bits of every `x`.
    pub fn fs<'a>(&mut self, xs: impl IntoIterator<Item = &'a f64>) {
        for x in xs {
            self.f(*x);
        }
    }

    /// Folds in `s` (its length, then its bytes).
    pub fn s(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.bytes(s.as_bytes());
    }
}
