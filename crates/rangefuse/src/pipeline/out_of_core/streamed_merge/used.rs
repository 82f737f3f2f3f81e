//! Which welded vertices a kept triangle uses, when the quality trim drops triangles:
//! the output keeps only those vertices, renumbered. One bit per vertex, so that the
//! trim costs little memory however large the mesh.

/// One bit per welded vertex: used by a kept triangle. Answers the new index of a
/// vertex (the used ones before it).
pub(super) struct Used {
    bits: Vec<u64>,
    before: Vec<u32>,
}

impl Used {
    /// `n` vertices, none used.
    pub(super) fn new(n: usize) -> Self {
        Used {
            bits: vec![0; n.div_ceil(64)],
            before: Vec::new(),
        }
    }
    /// Marks vertex `g` used.
    pub(super) fn set(&mut self, g: u32) {
        self.bits[g as usize / 64] |= 1 << (g % 64);
    }
    /// True when vertex `g` is used.
    pub(super) fn get(&self, g: u32) -> bool {
        self.bits[g as usize / 64] & (1 << (g % 64)) != 0
    }
    /// The used vertices; prepares [`Self::rank`] (call once every vertex is set).
    pub(super) fn count(&mut self) -> usize {
        let mut total = 0u32;
        self.before = self
            .bits
            .iter()
            .map(|w| {
                let b = total;
                total += w.count_ones();
                b
            })
            .collect();
        total as usize
    }
    /// The new index of the used vertex `g`.
    pub(super) fn rank(&self, g: u32) -> u32 {
        let w = g as usize / 64;
        self.before[w] + (self.bits[w] & ((1u64 << (g % 64)) - 1)).count_ones()
    }
}
