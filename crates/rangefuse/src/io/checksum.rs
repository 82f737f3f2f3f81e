//! CRC-32C (Castagnoli), through the `crc32c` crate (the one module that uses it): the
//! processor's CRC instruction where there is one (SSE 4.2, ARMv8), many times the speed
//! of a table. E57's binary pages carry it, and the tiled path's tile files end with it
//! so that a restart can tell a finished tile from a damaged one.

/// CRC-32C of `data`.
pub fn crc32c(data: &[u8]) -> u32 {
    crc32c::crc32c(data)
}

/// CRC-32C of the bytes before `data` (whose checksum is `crc`) followed by `data`, for
/// a checksum computed a part at a time.
pub fn crc32c_append(crc: u32, data: &[u8]) -> u32 {
    crc32c::crc32c_append(crc, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_value_and_parts() {
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(b""), 0);
        assert_eq!(crc32c_append(crc32c(b"1234"), b"56789"), 0xE306_9283);
    }
}
