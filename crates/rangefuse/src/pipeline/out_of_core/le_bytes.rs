//! Little-endian numbers in byte buffers: every binary file of the work folder (tile
//! files, spools, the merge's scratch files) stores its numbers this way, so that a
//! work folder on shared storage reads the same on every machine.

/// Appends `v` to `buf`, 4 bytes each.
pub(super) fn push_f32s(buf: &mut Vec<u8>, v: &[f32]) {
    for x in v {
        buf.extend_from_slice(&x.to_le_bytes());
    }
}

/// The first `N` f32 of `b`.
pub(super) fn f32s<const N: usize>(b: &[u8]) -> [f32; N] {
    std::array::from_fn(|k| f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap()))
}

/// The `k`-th f32 of `b`.
pub(super) fn f32_at(b: &[u8], k: usize) -> f32 {
    f32s::<1>(&b[4 * k..])[0]
}

/// The `k`-th u32 of `b`.
pub(super) fn u32_at(b: &[u8], k: usize) -> u32 {
    u32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap())
}

/// The `k`-th u64 of `b`.
pub(super) fn u64_at(b: &[u8], k: usize) -> u64 {
    u64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap())
}

/// The `k`-th u128 of `b`.
pub(super) fn u128_at(b: &[u8], k: usize) -> u128 {
    u128::from_le_bytes(b[16 * k..16 * k + 16].try_into().unwrap())
}
