//! Hashing of lattice points (`[i32; 3]` keys) for the sparse grids of every stage
//! (brick grids, corner values, tile plans, misalignment leaves). It lives at the bottom
//! of the crate so that those stages share one hasher without importing each other.

use std::hash::{BuildHasherDefault, Hasher};

/// A fast hasher for lattice points (`[i32; 3]` keys): FxHash-style word mixing with
/// the MurmurHash3 64-bit finaliser, so that all coordinate bits reach the low bits
/// `HashMap` indexes with. Not resistant to adversarial keys, which lattice points are
/// not.
#[derive(Debug, Clone, Copy, Default)]
pub struct LatticeHasher {
    state: u64,
}

impl LatticeHasher {
    #[inline]
    fn add(&mut self, word: u64) {
        self.state = (self.state.rotate_left(5) ^ word).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl Hasher for LatticeHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.add(u64::from_le_bytes([
                c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7],
            ]));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut w = [0u8; 8];
            w[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(w));
        }
    }

    #[inline]
    fn write_u32(&mut self, x: u32) {
        self.add(u64::from(x));
    }

    #[inline]
    fn write_i32(&mut self, x: i32) {
        self.add(u64::from(x as u32));
    }

    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.add(x);
    }

    #[inline]
    fn write_usize(&mut self, x: usize) {
        self.add(x as u64);
    }

    #[inline]
    fn finish(&self) -> u64 {
        // MurmurHash3 fmix64.
        let mut h = self.state;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }
}

/// Builds [`LatticeHasher`]s (what `HashMap::default()` needs).
pub type LatticeBuildHasher = BuildHasherDefault<LatticeHasher>;
