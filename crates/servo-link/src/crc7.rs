//! The Pololu CRC-7 (polynomial 0x91, bits taken least significant first).

/// CRC-7 of `message` as the Maestro expects it after a command (user's guide, "Cyclic
/// Redundancy Check (CRC) error detection").
///
/// # Examples
/// ```
/// assert_eq!(servo_link::crc7(&[0x84, 0x00, 0x70, 0x2E]), 0x2B);
/// assert_eq!(servo_link::crc7(&[0xAA, 0x0C, 0x04, 0x00, 0x70, 0x2E]), 0x22);
/// ```
pub fn crc7(message: &[u8]) -> u8 {
    const POLY: u8 = 0x91;
    let mut crc = 0u8;
    for &byte in message {
        crc ^= byte;
        for _ in 0..8 {
            if crc & 1 == 1 {
                crc ^= POLY;
            }
            crc >>= 1;
        }
    }
    crc
}
