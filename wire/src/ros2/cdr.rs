//! CDR payloads as ROS 2 writes them: a 4-byte encapsulation header (`CDR_LE` or `CDR_BE`,
//! options zero) and the message, aligned from the end of the header.

use super::RosMessage;
use byteorder::{BigEndian, LittleEndian};

/// Little-endian plain CDR, what every ROS 2 middleware on x86 and ARM writes.
const CDR_LE: [u8; 2] = [0x00, 0x01];
const CDR_BE: [u8; 2] = [0x00, 0x00];

/// Bytes that are not a message of the expected type.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    #[error("{0} bytes: shorter than the 4-byte CDR encapsulation header")]
    NoHeader(usize),
    #[error("encapsulation {0:#04x}{1:02x} is not plain CDR (only CDR_LE and CDR_BE are read)")]
    Encapsulation(u8, u8),
    #[error("not a {type_name}: {detail}")]
    Body {
        type_name: &'static str,
        detail: String,
    },
}

/// `message` as a CDR payload with its encapsulation header.
pub fn encode<M: RosMessage>(message: &M) -> Vec<u8> {
    let body = cdr_encoding::to_vec::<M, LittleEndian>(message)
        .expect("a message of plain fields serializes");
    let mut out = Vec::with_capacity(4 + body.len());
    out.extend_from_slice(&CDR_LE);
    out.extend_from_slice(&[0, 0]);
    out.extend_from_slice(&body);
    out
}

/// The message in a CDR payload, little- or big-endian.
pub fn decode<M: RosMessage>(payload: &[u8]) -> Result<M, CdrError> {
    let (header, body) = payload
        .split_at_checked(4)
        .ok_or(CdrError::NoHeader(payload.len()))?;
    let body_error = |e: cdr_encoding::Error| CdrError::Body {
        type_name: M::NAME,
        detail: e.to_string(),
    };
    let decoded = match [header[0], header[1]] {
        CDR_LE => cdr_encoding::from_bytes::<M, LittleEndian>(body),
        CDR_BE => cdr_encoding::from_bytes::<M, BigEndian>(body),
        _ => return Err(CdrError::Encapsulation(header[0], header[1])),
    };
    decoded.map(|(message, _)| message).map_err(body_error)
}

#[cfg(test)]
mod tests {
    use super::super::message::*;
    use super::*;

    #[test]
    fn a_pose_is_laid_out_as_ros_writes_it() {
        let pose = PoseStamped {
            header: Header {
                stamp: Time { sec: 7, nanosec: 9 },
                frame_id: "base".to_owned(),
            },
            pose: Pose {
                position: Point {
                    x: 1.5,
                    y: -2.0,
                    z: 0.0,
                },
                orientation: Quaternion::default(),
            },
        };
        let bytes = encode(&pose);
        // sec, nanosec, frame_id (its length 5 with the NUL, "base\0"), then the first f64
        // aligned to 8 from the end of the encapsulation header: 17 -> 24.
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        assert_eq!(&bytes[4..8], &7i32.to_le_bytes());
        assert_eq!(&bytes[12..16], &5u32.to_le_bytes());
        assert_eq!(&bytes[16..21], b"base\0");
        assert_eq!(&bytes[21..28], &[0; 7]);
        assert_eq!(&bytes[28..36], &1.5f64.to_le_bytes());
        assert_eq!(bytes.len(), 4 + 24 + 7 * 8);
        assert_eq!(decode::<PoseStamped>(&bytes).unwrap(), pose);
    }

    #[test]
    fn bad_payloads_are_errors_not_panics() {
        assert!(matches!(
            decode::<PoseStamped>(&[0, 1]),
            Err(CdrError::NoHeader(2))
        ));
        assert!(matches!(
            decode::<PoseStamped>(&[0, 7, 0, 0, 1, 2]),
            Err(CdrError::Encapsulation(0, 7))
        ));
        let mut truncated = encode(&Detection3DArray {
            detections: vec![Detection3D::default(); 3],
            ..Default::default()
        });
        truncated.truncate(truncated.len() - 5);
        let e = decode::<Detection3DArray>(&truncated).unwrap_err();
        assert!(
            e.to_string().contains("vision_msgs/msg/Detection3DArray"),
            "{e}"
        );
        // A sequence claiming four billion elements ends at the end of the bytes.
        let mut huge = encode(&Detection3DArray::default());
        let at = huge.len() - 4;
        huge[at..].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(decode::<Detection3DArray>(&huge).is_err());
    }

    #[test]
    fn big_endian_payloads_are_read() {
        let message = UInt8 { data: 3 };
        assert_eq!(decode::<UInt8>(&[0, 0, 0, 0, 3]).unwrap(), message);
        assert_eq!(
            DiagnosticArray::dds_name(),
            "diagnostic_msgs::msg::dds_::DiagnosticArray_"
        );
    }
}
