//! A reader of OMG CDR (XCDR1), the serialisation of ROS 2 messages in rosbag2.
//!
//! Hand-written rather than the `cdr` crate: the six message types need a dozen primitive reads,
//! and owning them lets every error say at which byte and in which field a message broke,
//! bound every length prefix by the bytes actually left (a corrupt length cannot allocate
//! gigabytes) and decode without serde's per-field indirection. See the crate README for the
//! measurement.

use std::fmt;

/// Why a message did not decode.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CdrError {
    /// Byte offset in the message (from its first byte, the encapsulation header included).
    pub offset: usize,
    /// What was being read, e.g. `header.frame_id`.
    pub field: &'static str,
    /// The problem.
    pub problem: String,
}

impl fmt::Display for CdrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "byte {}, field {}: {}",
            self.offset, self.field, self.problem
        )
    }
}

impl std::error::Error for CdrError {}

/// Length of the encapsulation header before the data; alignment counts from its end.
const HEADER_BYTES: usize = 4;

/// A cursor over one CDR-encoded message.
#[derive(Debug)]
pub struct CdrReader<'a> {
    /// The data after the encapsulation header.
    data: &'a [u8],
    position: usize,
    little_endian: bool,
}

impl<'a> CdrReader<'a> {
    /// Reads the 4-byte encapsulation header: plain CDR, big (`00 00`) or little (`00 01`)
    /// endian. Parameter lists and XCDR2, which no ROS 2 message of these types uses, are
    /// rejected by name.
    pub fn new(message: &'a [u8]) -> Result<Self, CdrError> {
        let error = |problem: String| CdrError {
            offset: 0,
            field: "encapsulation header",
            problem,
        };
        if message.len() < HEADER_BYTES {
            return Err(error(format!(
                "the message has {} bytes, fewer than the 4 of the header",
                message.len()
            )));
        }
        let little_endian = match [message[0], message[1]] {
            [0, 0] => false,
            [0, 1] => true,
            [0, 2] | [0, 3] => {
                return Err(error(
                    "parameter-list CDR (PL_CDR) is not supported; expected plain CDR".into(),
                ));
            }
            [0, 6..=11] => {
                return Err(error(
                    "XCDR2 is not supported; expected plain CDR (XCDR1), as rosbag2 records".into(),
                ));
            }
            other => {
                return Err(error(format!(
                    "unknown encapsulation {:02x} {:02x}; is this CDR?",
                    other[0], other[1]
                )));
            }
        };
        Ok(CdrReader {
            data: &message[HEADER_BYTES..],
            position: 0,
            little_endian,
        })
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.position
    }

    fn error(&self, field: &'static str, problem: String) -> CdrError {
        CdrError {
            offset: HEADER_BYTES + self.position,
            field,
            problem,
        }
    }

    /// Takes an `N`-byte primitive, aligned to `N` bytes from the end of the header.
    fn take<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], CdrError> {
        let padding = (N - self.position % N) % N;
        let start = self.position + padding;
        let bytes = self.data.get(start..start + N).ok_or_else(|| {
            self.error(
                field,
                format!("the message ends before this {N}-byte value"),
            )
        })?;
        self.position = start + N;
        // `get` returned exactly N bytes.
        Ok(bytes.try_into().unwrap_or([0; N]))
    }

    /// An `int8` (or `char`/`octet`).
    pub fn i8(&mut self, field: &'static str) -> Result<i8, CdrError> {
        Ok(i8::from_ne_bytes(self.take::<1>(field)?))
    }

    /// An `N`-byte number's bytes in little-endian order, whatever the message's order.
    fn little_endian_bytes<const N: usize>(
        &mut self,
        field: &'static str,
    ) -> Result<[u8; N], CdrError> {
        let mut bytes = self.take::<N>(field)?;
        if !self.little_endian {
            bytes.reverse();
        }
        Ok(bytes)
    }

    /// An `int32`.
    pub fn i32(&mut self, field: &'static str) -> Result<i32, CdrError> {
        Ok(i32::from_le_bytes(self.little_endian_bytes(field)?))
    }

    /// A `uint32`.
    pub fn u32(&mut self, field: &'static str) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.little_endian_bytes(field)?))
    }

    /// A `float64`, which must be finite: NaN or infinity in a pose or wrench is a sensor or
    /// driver fault, not a measurement.
    pub fn f64(&mut self, field: &'static str) -> Result<f64, CdrError> {
        let value = f64::from_le_bytes(self.little_endian_bytes(field)?);
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.error(field, format!("{value} is not a finite number")))
        }
    }

    /// Three `float64` (a `geometry_msgs/Vector3` or `Point`).
    pub fn vector3(&mut self, field: &'static str) -> Result<[f64; 3], CdrError> {
        Ok([self.f64(field)?, self.f64(field)?, self.f64(field)?])
    }

    /// A sequence length, checked against the bytes left at `element_bytes` each.
    pub fn sequence_length(
        &mut self,
        field: &'static str,
        element_bytes: usize,
    ) -> Result<usize, CdrError> {
        let length = self.u32(field)? as usize;
        if length.saturating_mul(element_bytes.max(1)) > self.remaining() {
            return Err(self.error(
                field,
                format!(
                    "a sequence of {length} elements does not fit in the {} bytes left",
                    self.remaining()
                ),
            ));
        }
        Ok(length)
    }

    /// A `string`: length (with the terminating NUL), UTF-8 bytes, NUL.
    pub fn string(&mut self, field: &'static str) -> Result<String, CdrError> {
        let length = self.sequence_length(field, 1)?;
        let bytes = &self.data[self.position..self.position + length];
        self.position += length;
        let text = match bytes.split_last() {
            None => &[][..],
            Some((0, text)) => text,
            Some(_) => {
                return Err(self.error(field, "the string does not end in a NUL byte".into()));
            }
        };
        String::from_utf8(text.to_vec())
            .map_err(|_| self.error(field, "the string is not valid UTF-8".into()))
    }

    /// A `sequence<float64>`.
    pub fn f64_sequence(&mut self, field: &'static str) -> Result<Vec<f64>, CdrError> {
        let length = self.sequence_length(field, 8)?;
        (0..length).map(|_| self.f64(field)).collect()
    }

    /// A `sequence<string>`.
    pub fn string_sequence(&mut self, field: &'static str) -> Result<Vec<String>, CdrError> {
        // Each string takes at least its 4-byte length.
        let length = self.sequence_length(field, 4)?;
        (0..length).map(|_| self.string(field)).collect()
    }
}

/// Writes CDR as rosbag2 records it (little endian unless asked otherwise): the counterpart of
/// [`CdrReader`], for tests, fuzz seeds and tools that make bags.
pub struct CdrWriter {
    bytes: Vec<u8>,
    little_endian: bool,
}

impl CdrWriter {
    /// Starts a message with its encapsulation header.
    pub fn new(little_endian: bool) -> Self {
        CdrWriter {
            bytes: vec![0, u8::from(little_endian), 0, 0],
            little_endian,
        }
    }

    fn align(&mut self, n: usize) {
        while (self.bytes.len() - HEADER_BYTES) % n != 0 {
            self.bytes.push(0);
        }
    }

    /// An `int8`.
    pub fn i8(&mut self, value: i8) -> &mut Self {
        self.bytes.extend(value.to_ne_bytes());
        self
    }

    /// An `N`-byte number, aligned, given in little-endian order.
    fn number<const N: usize>(&mut self, mut little_endian_bytes: [u8; N]) -> &mut Self {
        self.align(N);
        if !self.little_endian {
            little_endian_bytes.reverse();
        }
        self.bytes.extend(little_endian_bytes);
        self
    }

    /// An `int32`.
    pub fn i32(&mut self, value: i32) -> &mut Self {
        self.number(value.to_le_bytes())
    }

    /// A `uint32`.
    pub fn u32(&mut self, value: u32) -> &mut Self {
        self.number(value.to_le_bytes())
    }

    /// A `float64`.
    pub fn f64(&mut self, value: f64) -> &mut Self {
        self.number(value.to_le_bytes())
    }

    /// A `string`.
    pub fn string(&mut self, value: &str) -> &mut Self {
        self.u32(u32::try_from(value.len() + 1).unwrap_or(u32::MAX));
        self.bytes.extend(value.as_bytes());
        self.bytes.push(0);
        self
    }

    /// A sequence length.
    pub fn length(&mut self, length: usize) -> &mut Self {
        self.u32(u32::try_from(length).unwrap_or(u32::MAX))
    }

    /// The message.
    pub fn finish(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_header() {
        for little_endian in [true, false] {
            let bytes = CdrWriter::new(little_endian)
                .i8(-3)
                .f64(1.5)
                .string("base")
                .f64(-2.0)
                .finish();
            // int8 at 0, float64 at 8, string at 16..25, float64 at 32 (offsets after the
            // header, whose 4 bytes would misalign them if counted).
            assert_eq!(bytes.len(), 4 + 8 + 8 + 4 + 5 + 7 + 8);
            let mut reader = CdrReader::new(&bytes).unwrap();
            assert_eq!(reader.i8("a").unwrap(), -3);
            assert_eq!(reader.f64("b").unwrap(), 1.5);
            assert_eq!(reader.string("c").unwrap(), "base");
            assert_eq!(reader.f64("d").unwrap(), -2.0);
            assert_eq!(reader.remaining(), 0);
        }
    }

    #[test]
    fn bad_input_is_an_error_with_its_offset() {
        assert!(CdrReader::new(&[0, 1]).is_err());
        assert!(
            CdrReader::new(&[0, 7, 0, 0])
                .unwrap_err()
                .problem
                .contains("XCDR2")
        );
        let bytes = CdrWriter::new(true).u32(1_000_000).finish();
        let err = CdrReader::new(&bytes).unwrap().string("name").unwrap_err();
        assert_eq!((err.offset, err.field), (8, "name"));
        let bytes = CdrWriter::new(true).f64(f64::NAN).finish();
        assert!(CdrReader::new(&bytes).unwrap().f64("x").is_err());
        let bytes = CdrWriter::new(true).u32(2).i8(65).i8(66).finish();
        let err = CdrReader::new(&bytes).unwrap().string("s").unwrap_err();
        assert!(err.problem.contains("NUL"), "{err}");
    }
}
