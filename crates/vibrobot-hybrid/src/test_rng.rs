//! A small deterministic generator for the tests' random cases (Marsaglia's xorshift64): a
//! fixed seed gives the same cases on every machine, with no dependency.

/// xorshift64 state (never 0).
pub(crate) struct XorShift(u64);

impl XorShift {
    /// A generator from a non-zero seed.
    pub(crate) fn new(seed: u64) -> Self {
        assert_ne!(seed, 0, "xorshift needs a non-zero seed");
        XorShift(seed)
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        let mut s = self.0;
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        self.0 = s;
        s
    }

    /// Uniform in `[0, 1)`, from the top 53 bits.
    pub(crate) fn unit(&mut self) -> f64 {
        Self::to_unit(self.next_u64())
    }

    /// The top 53 bits of `bits` as a number in `[0, 1)`.
    pub(crate) fn to_unit(bits: u64) -> f64 {
        (bits >> 11) as f64 / (1u64 << 53) as f64
    }
}
