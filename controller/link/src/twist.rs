//! ROS 2 `geometry_msgs/Twist` in CDR, for zenoh-bridge-ros2dds (`--ros2-twist KEY`).
//!
//! The payload is the 4-byte encapsulation header `00 01 00 00` (CDR, little-endian) and six
//! little-endian `f64`: linear x, y, z (m/s) and angular x, y, z (rad/s), 52 bytes. A walk
//! command's mm/s become m/s and its deg/s become rad/s; z linear and x, y angular are zero.
//! The zenoh key is the ROS topic without its leading `/` (e.g. `cmd_vel`).

use crate::WalkCommand;

/// Bytes of an encoded Twist.
pub const TWIST_CDR_LEN: usize = 52;

/// The CDR little-endian encapsulation header.
pub const CDR_LE_HEADER: [u8; 4] = [0, 1, 0, 0];

/// Encodes a walk command as a CDR Twist.
pub fn twist_cdr(cmd: &WalkCommand) -> [u8; TWIST_CDR_LEN] {
    let values = [
        cmd.vx / 1000.0,
        cmd.vy / 1000.0,
        0.0,
        0.0,
        0.0,
        cmd.vtheta.to_radians(),
    ];
    let mut out = [0u8; TWIST_CDR_LEN];
    out[..4].copy_from_slice(&CDR_LE_HEADER);
    for (chunk, v) in out[4..].chunks_exact_mut(8).zip(values) {
        chunk.copy_from_slice(&v.to_le_bytes());
    }
    out
}

/// Decodes a CDR Twist into `[linear x, y, z, angular x, y, z]` (m/s, rad/s); `None` unless
/// the buffer is 52 bytes with the little-endian header.
pub fn decode_twist_cdr(bytes: &[u8]) -> Option<[f64; 6]> {
    if bytes.len() != TWIST_CDR_LEN || bytes[..4] != CDR_LE_HEADER {
        return None;
    }
    let mut out = [0.0; 6];
    for (v, chunk) in out.iter_mut().zip(bytes[4..].chunks_exact(8)) {
        let mut b = [0u8; 8];
        b.copy_from_slice(chunk);
        *v = f64::from_le_bytes(b);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twist_is_52_bytes_with_header_and_si_values() {
        let cmd = WalkCommand {
            vx: 120.0,
            vy: -70.0,
            vtheta: 30.0,
            ..WalkCommand::default()
        };
        let b = twist_cdr(&cmd);
        assert_eq!(b.len(), 52);
        assert_eq!(&b[..4], &[0x00, 0x01, 0x00, 0x00]);
        // linear.x = 0.12 m/s, little-endian.
        assert_eq!(&b[4..12], &0.12f64.to_le_bytes());
        let v = decode_twist_cdr(&b).unwrap();
        assert_eq!(v[0], 0.12);
        assert_eq!(v[1], -0.07);
        assert_eq!([v[2], v[3], v[4]], [0.0; 3]);
        assert!((v[5] - std::f64::consts::PI / 6.0).abs() < 1e-15);
        assert_eq!(decode_twist_cdr(&b[..51]), None);
        let mut be = b;
        be[1] = 0;
        assert_eq!(decode_twist_cdr(&be), None);
    }
}
